"""The report pipeline: ``python -m sim.report --out DIR --quick`` end to end."""

import json
import re

import pytest
from PIL import Image

from sim import report

SECTIONS = ("iterations", "contraction", "precision", "increasing", "blocks", "speed",
            "movingai", "figure1")


@pytest.fixture(scope="module")
def quick_report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    assert report.main(["--out", str(out), "--quick"]) == 0
    return out


def _tables(md: str):
    """Markdown tables as lists of rows (header, separator and data lines)."""
    tables, cur = [], []
    for line in md.splitlines() + [""]:
        if line.startswith("|"):
            cur.append(line)
        elif cur:
            tables.append(cur)
            cur = []
    return tables


def test_every_table_has_data_rows(quick_report):
    md = (quick_report / "report.md").read_text()
    tables = _tables(md)
    assert len(tables) >= 10
    for t in tables:
        assert len(t) >= 3, f"table without data rows: {t[0]}"
        assert re.fullmatch(r"\|(---\|)+", t[1]), t[1]
        width = t[0].count("|")
        assert all(row.count("|") == width for row in t), t[0]


def test_every_figure_exists_and_is_png(quick_report):
    md = (quick_report / "report.md").read_text()
    figures = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md)
    assert len(figures) >= 7
    for name in figures:
        path = quick_report / name
        assert path.exists(), name
        with Image.open(path) as im:
            assert im.format == "PNG"
            im.verify()
            assert im.size[0] > 100 and im.size[1] > 100


def test_json_sections_and_values(quick_report):
    js = json.loads((quick_report / "report.json").read_text())
    for key in SECTIONS + ("summary", "paper", "machine"):
        assert key in js, key
    assert js["mode"] == "quick"
    # Every section says how it was produced and has at least one table.
    for key in SECTIONS:
        assert js[key]["how"] and js[key]["tables"], key
    # 1-wide corridors need about 1.9 bits per cell.
    slope = js["precision"]["fits"]["corridor w=1"]["vs_L"]["slope"]
    assert 1.5 < slope < 2.3
    # Empty rooms: iterations linear in the number of nodes.
    assert js["iterations"]["fits"]["empty room"]["vs_nodes"]["r2"] > 0.95
    # The measured rate is the Jacobi matrix's largest eigenvalue.
    for room in js["contraction"]["rooms"]:
        assert room["ratio_to_exact"] == pytest.approx(1.0, abs=0.02)
        assert 0 < room["rate_slope"] < 1
    # The cycle model's parts add up to its total and nothing is left unexplained.
    cm = js["speed"]["cycle_model"]
    assert sum(cm["parts"].values()) == cm["cycles"]
    assert "other (not broken down)" not in cm["parts"]
    # The cycle model was checked against the simulated hardware, cycle for cycle.
    for check in js["speed"]["simulated_cycle_check"]:
        assert check["equal"] is True and check["simulated_cycles"] == check["model_cycles"]
    # The paper's figures are quoted, ours are compared with them.
    assert js["paper"]["speed_factor_maze19008"] == 540.0
    assert any("paper's" in row["ratio"] for row in js["summary"])
    # Every path of the quick benchmark reaches its goal.
    assert js["movingai"]["discrete_reached"] == js["movingai"]["total"]


def test_cycle_model_table_matches_golden():
    from hdl.params import HarmonicConfig
    from sim import golden
    from sim.maps import generators

    g = generators.perfect_maze(2, 3, corridor=3, wall=1, seed=2)
    cfg = HarmonicConfig(array=(6, 6), blocks=(2, 3), pmax=64, iters=3, hardware=False)
    goal = report.first_free(g.free)
    table = report.cycle_model_table(cfg, g.free, [goal])
    r = golden.GoldenModel(cfg, golden.prepare(g.free, [goal], cfg)).run()
    assert table["cycles"] == r.cycles
    assert table["block_iterations"] == r.block_iterations
    assert sum(table["parts"].values()) == r.cycles
    assert sum(d["block_iterations"] for d in table["per_precision"].values()) \
        == r.block_iterations


def test_min_bits_corridor():
    from sim.maps import generators

    g = generators.corridor(10)
    mb = report.min_bits(g.free, g.goals)
    assert mb["bits"] is not None and 14 <= mb["bits"] <= 22


def test_bad_arguments(tmp_path, capsys):
    assert report.main(["--out", str(tmp_path / "x"), "--only", "nope"]) == 2
    assert "unknown experiment" in capsys.readouterr().err
