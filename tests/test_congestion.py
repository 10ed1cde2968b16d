"""Tests of gen.congestion: router2's heatmaps folded by kind of net and region."""

import pytest

from gen.congestion import format_congestion, main, net_kind, read_congestion


def _heatmap(tmp_path, iteration, nets, tiles):
    (tmp_path / f"hm_congestion_by_net_{iteration}.csv").write_text(
        "".join(f"{name},{count}\n" for name, count in nets))
    # A line per tile column (X), a value per tile row (Y), with nextpnr's trailing comma.
    (tmp_path / f"hm_congestion_by_coordinate_{iteration}.csv").write_text(
        "".join(",".join(str(v) for v in column) + ",\n" for column in tiles))


def test_net_kind_drops_indices_and_packing():
    assert net_kind("datapath.cluster_3_4.bits[7]") == "datapath.cluster_#_#.bits[#]"
    assert (net_kind("datapath.cluster_0_0.host__wdata_TRELLIS_FF_Q_1_DI_LUT4_Z")
            == "datapath.cluster_#_#.host__wdata")
    assert net_kind("datapath.cluster_1_2.cluster.ram.0.0_DIA3") == (
        "datapath.cluster_#_#.cluster.ram.#.#_DIA#")


def test_kinds_and_regions_of_the_last_iteration(tmp_path):
    _heatmap(tmp_path, 1, [("a_1.x", 9)], [[9, 0], [0, 0]])
    _heatmap(tmp_path, 12, [("datapath.cluster_0_1.bits[2]", 3),
                            ("datapath.cluster_2_0.bits[5]", 4),
                            ("window.window_cols_7", 5)],
             # 4 columns x 3 rows of tiles; regions of 2: 2 x 2 of them.
             [[1, 0, 2], [0, 0, 0], [0, 3, 0], [0, 0, 6]])
    result = read_congestion(tmp_path / "hm", region=2)
    assert result["iteration"] == 12 and result["overuse"] == 12
    assert result["kinds"] == [("datapath.cluster_#_#.bits[#]", 7, 2),
                               ("window.window_cols_#", 5, 1)]
    assert result["regions"] == [[1, 3], [2, 6]]
    text = format_congestion(result, top=1)
    assert "router2 iteration 12: overuse 12" in text
    assert "datapath.cluster_#_#.bits[#]" in text and "(1 more kinds)" in text
    assert read_congestion(tmp_path / "hm", iteration=1)["kinds"] == [("a_#.x", 9, 1)]


def test_missing_heatmap_is_one_line(tmp_path, capsys):
    assert main([str(tmp_path / "hm")]) == 2
    assert capsys.readouterr().err.startswith(f"error: no router2 heatmap at {tmp_path / 'hm'}")
    _heatmap(tmp_path, 3, [("n", 1)], [[1]])
    assert main([str(tmp_path / "hm"), "--iteration", "4"]) == 2
    assert "no heatmap of iteration 4" in capsys.readouterr().err
    (tmp_path / "hm_congestion_by_net_3.csv").write_text("n,lots\n")
    with pytest.raises(ValueError, match="not a heatmap line"):
        read_congestion(tmp_path / "hm")
    assert main([str(tmp_path / "hm")]) == 2
