"""Tests of gen.floorplan: the cluster RAMs' sites in the array's order (nextpnr-ecp5)."""

import json
import subprocess

import pytest
from amaranth.back import verilog
from amaranth.hdl import Module
from amaranth.lib import memory, wiring
from amaranth.lib.wiring import In, Out

from gen import timing
from gen.floorplan import EBR_SITES, cluster_ram_sites, constrain_cluster_rams
from gen.timing import ToolNotFoundError, estimate_fmax, find_tool


def test_the_85f_has_208_dp16kd_sites():
    chip = EBR_SITES["85k"]
    assert len(chip["rows"]) * len(chip["columns"]) == 208
    assert list(chip["columns"]) == sorted(set(chip["columns"]))
    assert all(0 <= y < chip["grid"][1] for y in chip["rows"])


@pytest.mark.parametrize("size", sorted(timing.DESIGN_SIZES))
def test_sites_keep_the_array_order(size):
    rows, cols = timing.DESIGN_SIZES[size].cluster_grid
    sites = cluster_ram_sites((rows, cols))
    assert sorted(sites) == [(i, j) for i in range(rows) for j in range(cols)]
    assert len(set(sites.values())) == rows * cols

    def xy(site):
        x, y, _ = site.split("/")
        return int(x[1:]), int(y[1:])

    for i in range(rows):
        # A row of clusters lies in one row of sites, west to east.
        xs, ys = zip(*(xy(sites[i, j]) for j in range(cols)))
        assert len(set(ys)) == 1 and list(xs) == sorted(xs) and len(set(xs)) == cols
    for j in range(cols):
        # A column of clusters runs north to south (equal Y: cluster rows sharing a site row).
        ys = [xy(sites[i, j])[1] for i in range(rows)]
        assert ys == sorted(ys)


def test_no_room_or_no_table_is_a_clear_error():
    with pytest.raises(ValueError, match="22x12 clusters do not fit the 85k device"):
        cluster_ram_sites((22, 12))
    with pytest.raises(ValueError, match="no DP16KD site table for device '25k'"):
        cluster_ram_sites((2, 2), device="25k")
    with pytest.raises(ValueError, match="cluster grid must be positive"):
        cluster_ram_sites((0, 3))


def test_floorplan_needs_a_design_size(tmp_path, capsys):
    assert timing.main([str(tmp_path / "any.v"), "--top", "any", "--floorplan"]) == 2
    assert capsys.readouterr().err == ("error: --floorplan is for --design: a Verilog file "
                                       "names no cluster grid\n")


def test_only_cluster_rams_get_a_site():
    cells = {
        "datapath.cluster_1_0.cluster.ram.0.0": {"type": "DP16KD", "attributes": {}},
        "datapath.cluster_0_1.cluster.ram.0.0": {"type": "DP16KD"},
        "border.north_ram_0.0.0": {"type": "DP16KD", "attributes": {}},
        "datapath.cluster_0_0.cluster.node_0_0.h": {"type": "TRELLIS_FF", "attributes": {}},
    }
    netlist = {"modules": {"top": {"cells": cells}}}
    assert constrain_cluster_rams(netlist, (2, 2)) == 2
    sites = cluster_ram_sites((2, 2))
    assert cells["datapath.cluster_1_0.cluster.ram.0.0"]["attributes"]["BEL"] == sites[1, 0]
    assert cells["datapath.cluster_0_1.cluster.ram.0.0"]["attributes"]["BEL"] == sites[0, 1]
    assert "BEL" not in cells["border.north_ram_0.0.0"]["attributes"]
    assert "BEL" not in cells["datapath.cluster_0_0.cluster.node_0_0.h"]["attributes"]


class _Cluster(wiring.Component):
    """A RAM named like a cluster's, read into a register."""
    addr: In(10)
    data: Out(18)

    def elaborate(self, platform):
        m = Module()
        m.submodules.ram = ram = memory.Memory(shape=18, depth=1024, init=range(1024))
        rd = ram.read_port()
        m.d.comb += rd.addr.eq(self.addr)
        m.d.sync += self.data.eq(rd.data)
        return m


class _Wrap(wiring.Component):
    addr: In(10)
    data: Out(18)

    def elaborate(self, platform):
        m = Module()
        m.submodules.cluster = inner = _Cluster()
        m.d.comb += [inner.addr.eq(self.addr), self.data.eq(inner.data)]
        return m


class _TwoClusters(wiring.Component):
    addr: In(10)
    data: Out(18)

    def elaborate(self, platform):
        m = Module()
        m.submodules.cluster_0_0 = a = _Wrap()
        m.submodules.cluster_0_1 = b = _Wrap()
        m.d.comb += [a.addr.eq(self.addr), b.addr.eq(~self.addr),
                     self.data.eq(a.data ^ b.data)]
        return m


def _tools_missing():
    try:
        find_tool("yosys")
        find_tool("nextpnr-ecp5")
    except ToolNotFoundError as exc:
        return str(exc)
    return None


@pytest.fixture(scope="module")
def two_clusters_v(tmp_path_factory):
    path = tmp_path_factory.mktemp("floorplan") / "two.v"
    path.write_text(verilog.convert(_TwoClusters(), name="two"))
    return path


def _rams(netlist_path, attribute):
    modules = json.loads(netlist_path.read_text())["modules"]
    return {name: cell["attributes"].get(attribute) for module in modules.values()
            for name, cell in module["cells"].items() if cell["type"] == "DP16KD"}


@pytest.mark.skipif(_tools_missing() is not None, reason=str(_tools_missing()))
def test_the_netlist_nextpnr_reads_carries_the_sites(two_clusters_v, tmp_path):
    result = estimate_fmax(two_clusters_v, "two", seeds=(1,), work_dir=tmp_path,
                           cluster_grid=(1, 2))
    assert result["floorplan"] == {"grid": [1, 2], "rams": 2}
    assert result["runs"][0]["fmax_mhz"] > 0
    assert "floorplan: 2 cluster RAM(s) of the 1x2 clusters" in timing.format_table(result)
    sites = cluster_ram_sites((1, 2))
    bels = _rams(tmp_path / "two_ecp5.json", "BEL")
    assert bels == {name: sites[0, int(name.split(".")[0][-1])] for name in bels}
    assert len(bels) == 2
    with pytest.raises(ValueError, match="the cluster floorplan is the ECP5's"):
        estimate_fmax(two_clusters_v, "two", family="ice40", cluster_grid=(1, 2))
    with pytest.raises(ValueError, match="no DP16KD site table for device '25k'"):
        estimate_fmax(two_clusters_v, "two", device="25k", cluster_grid=(1, 2))


@pytest.mark.slow
@pytest.mark.skipif(_tools_missing() is not None, reason=str(_tools_missing()))
def test_nextpnr_places_the_rams_at_their_sites(two_clusters_v, tmp_path):
    estimate_fmax(two_clusters_v, "two", seeds=(1,), work_dir=tmp_path, cluster_grid=(1, 2))
    subprocess.run([*find_tool("nextpnr-ecp5"), "--85k", "--package", "CABGA756",
                    "--json", "two_ecp5.json", "--no-route", "--write", "placed.json"],
                   cwd=tmp_path, check=True, capture_output=True, timeout=600)
    assert _rams(tmp_path / "placed.json", "NEXTPNR_BEL") == _rams(tmp_path / "two_ecp5.json",
                                                                  "BEL")
