"""``harmonic generate``: the whole design, single units, the Virtex-4 project, lint."""

import json
import re
import shutil
import subprocess
import sys

import pytest

from gen.lint import lint

SMALL = ["--array", "6x12", "--blocks", "2x2", "--pmax", "32", "--schedule", "16,32",
         "--iters", "3"]


def harmonic(*args):
    return subprocess.run([sys.executable, "-m", "gen.cli", *map(str, args)],
                          capture_output=True, text=True)


@pytest.fixture(scope="module")
def design(tmp_path_factory):
    out = tmp_path_factory.mktemp("design") / "out"
    r = harmonic("generate", *SMALL, "--out", out, "-q")
    assert r.returncode == 0, r.stderr
    return out


def test_whole_design_and_ise_project(design):
    report = json.loads((design / "report.json").read_text())
    assert report["config"]["blocks"] == [2, 2] and report["config"]["pmax"] == 32
    top = (design / "top.v").read_text()
    assert re.search(r"^module top\(", top, re.M)
    assert re.search(r"^module harmonic_cluster\(", top, re.M)
    assert len(re.findall(r"^\s*harmonic_cluster \S+ \(", top, re.M)) == 4  # 2x2 clusters
    ise = design / "ise"
    prj = (ise / "harmonic.prj").read_text()
    assert "harmonic.v" in prj and "harmonic_cluster.v" in prj
    ucf = (ise / "harmonic.ucf").read_text()
    assert 'TIMESPEC "TS_clk" = PERIOD "clk" 6.667 ns HIGH 50%;' in ucf
    assert "-p xc4vlx160ff1513-12" in (ise / "harmonic.xst").read_text()
    assert report["block_rams"]["clusters"] == 4 and report["block_rams"]["border"] == 4


@pytest.mark.skipif(shutil.which("iverilog") is None, reason="apt-get install iverilog")
def test_generated_verilog_compiles_in_icarus(design, tmp_path):
    r = subprocess.run(["iverilog", "-g2005", "-s", "top", "-o", str(tmp_path / "a.vvp"),
                        str(design / "top.v")], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


def test_generated_verilog_is_lint_clean_with_the_explained_waivers(design):
    result = lint(design / "top.v", "top")
    assert result["clean"], result["messages"][:5]
    raw = lint(design / "top.v", "top", waivers=False)
    assert not raw["clean"]          # the waivers do waive something: the check can fail
    assert set(raw["by_rule"]) <= {"UNUSEDSIGNAL", "WIDTHEXPAND", "WIDTHTRUNC", "PROCASSINIT",
                                   "CASEINCOMPLETE", "UNSIGNED", "DECLFILENAME"}


@pytest.mark.parametrize("unit", ["node", "cluster"])
def test_single_units(tmp_path, unit):
    out = tmp_path / unit
    r = harmonic("generate", "--unit", unit, "--out", out, "-q")
    assert r.returncode == 0, r.stderr
    text = (out / f"{unit}.v").read_text()
    assert re.search(rf"^module {unit}\(", text, re.M)
    assert json.loads((out / "report.json").read_text())["unit"] == unit
