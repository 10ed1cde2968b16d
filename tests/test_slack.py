"""Tests of gen.slack: every endpoint's slack from nextpnr's SDF, failing ones by kind."""

import pytest

from gen.slack import endpoint_slack, failing_kinds, format_slack, main, read_sdf

# Two nodes' send registers (h) feed a LUT each into a flag register; a third register path
# is short. Delays in ps as nextpnr writes them (min:typ:max; the maximum counts).
SDF = r"""(DELAYFILE
  (SDFVERSION "3.0")
  (DESIGN "top")
  (TIMESCALE 1ps)
  (CELL
    (CELLTYPE "top")
    (INSTANCE )
    (DELAY
      (ABSOLUTE
        (INTERCONNECT c_0_0.node_0_1.h_TRELLIS_FF_Q/Q c_0_0.node_0_2.s_LUT4_Z/A (100:200:4000))
        (INTERCONNECT c_0_0.node_0_2.s_LUT4_Z/F c_0_0.node_0_2.changed_TRELLIS_FF_Q/DI (0:0:300))
        (INTERCONNECT c_1_3.node_2_5.h_TRELLIS_FF_Q/Q c_1_3.node_2_4.s_LUT4_Z/B (0:0:3500))
        (INTERCONNECT c_1_3.node_2_4.s_LUT4_Z/F c_1_3.node_2_4.changed_TRELLIS_FF_Q/DI (0:0:200))
        (INTERCONNECT c_1_3.node_2_4.s_LUT4_Z/F \$out\[3\]_FF/DI (0:0:100))
        (INTERCONNECT host.reg_FF/Q host.value_FF/DI (0:0:900))
      )
    )
  )
  (CELL
    (CELLTYPE "TRELLIS_FF")
    (INSTANCE c_0_0.node_0_1.h_TRELLIS_FF_Q)
    (DELAY (ABSOLUTE (IOPATH CLK Q (430:477:525) (430:477:525))))
  )
  (CELL
    (CELLTYPE "TRELLIS_FF")
    (INSTANCE c_1_3.node_2_5.h_TRELLIS_FF_Q)
    (DELAY (ABSOLUTE (IOPATH CLK Q (430:477:525) (430:477:525))))
  )
  (CELL
    (CELLTYPE "TRELLIS_FF")
    (INSTANCE host.reg_FF)
    (DELAY (ABSOLUTE (IOPATH CLK Q (430:477:525) (430:477:525))))
  )
  (CELL
    (CELLTYPE "TRELLIS_COMB")
    (INSTANCE c_0_0.node_0_2.s_LUT4_Z)
    (DELAY (ABSOLUTE (IOPATH A F (200:218:236) (200:218:236))))
  )
  (CELL
    (CELLTYPE "TRELLIS_COMB")
    (INSTANCE c_1_3.node_2_4.s_LUT4_Z)
    (DELAY (ABSOLUTE (IOPATH B F (200:218:236) (200:218:236))))
  )
  (CELL
    (CELLTYPE "TRELLIS_FF")
    (INSTANCE c_0_0.node_0_2.changed_TRELLIS_FF_Q)
    (TIMINGCHECK (SETUPHOLD (posedge DI) (posedge CLK) (0:0:10) (267:285:303)))
  )
  (CELL
    (CELLTYPE "TRELLIS_FF")
    (INSTANCE c_1_3.node_2_4.changed_TRELLIS_FF_Q)
    (TIMINGCHECK (SETUPHOLD (posedge DI) (posedge CLK) (0:0:10) (267:285:303)))
  )
  (CELL
    (CELLTYPE "TRELLIS_FF")
    (INSTANCE \$out\[3\]_FF)
    (TIMINGCHECK (SETUPHOLD (posedge DI) (posedge CLK) (0:0:0) (267:285:303)))
  )
  (CELL
    (CELLTYPE "TRELLIS_FF")
    (INSTANCE host.value_FF)
    (TIMINGCHECK (SETUPHOLD (negedge DI) (posedge CLK) (0:0:20) (267:285:303)))
  )
)
"""


@pytest.fixture
def sdf(tmp_path):
    path = tmp_path / "top.sdf"
    path.write_text(SDF)
    return path


def test_slack_of_every_endpoint(sdf):
    result = endpoint_slack(read_sdf(sdf), 4000.0)
    # clock-to-out 525 + net + LUT 236 + net + setup, against a 4 ns period.
    assert result["slack"] == {
        "c_0_0.node_0_2.changed_TRELLIS_FF_Q/DI": 4000 - (525 + 4000 + 236 + 300) - 10,
        "c_1_3.node_2_4.changed_TRELLIS_FF_Q/DI": 4000 - (525 + 3500 + 236 + 200) - 10,
        "$out[3]_FF/DI": 4000 - (525 + 3500 + 236 + 100),
        "host.value_FF/DI": 4000 - (525 + 900) - 20,
    }
    assert result["start"]["$out[3]_FF/DI"] == "c_1_3.node_2_5.h_TRELLIS_FF_Q/Q"
    assert [pin for pin, _ in result["path"]("c_0_0.node_0_2.changed_TRELLIS_FF_Q/DI")] == [
        "c_0_0.node_0_1.h_TRELLIS_FF_Q/Q", "c_0_0.node_0_2.s_LUT4_Z/A",
        "c_0_0.node_0_2.s_LUT4_Z/F", "c_0_0.node_0_2.changed_TRELLIS_FF_Q/DI"]


def test_failing_endpoints_by_kind(sdf):
    result = endpoint_slack(read_sdf(sdf), 4000.0)
    text = format_slack(result, 4000.0, paths=1)
    assert text.splitlines()[0] == ("4 endpoints at 250.0 MHz (4000 ps): 3 failing, worst "
                                    "slack -1071 ps (fmax 197.2 MHz)")
    # Numbers folded, packing suffixes dropped: the two nodes' flags are one kind.
    assert "       2  c_#_#.node_#_#.changed" in text
    assert "       2  c_#_#.node_#_#.h -> c_#_#.node_#_#.changed" in text
    assert "path to c_0_0.node_0_2.changed_TRELLIS_FF_Q/DI (slack -1071 ps):" in text
    assert "host.value" not in text
    # At a slower clock nothing fails and no kinds are listed.
    slow = format_slack(endpoint_slack(read_sdf(sdf), 6000.0), 6000.0)
    assert "0 failing" in slow and "kind of endpoint" not in slow


def test_command_and_its_errors(sdf, tmp_path, capsys):
    assert main([str(sdf), "--freq", "250"]) == 0
    assert "3 failing" in capsys.readouterr().out
    bad = tmp_path / "top.v"
    bad.write_text("module top; endmodule\n")
    assert main([str(bad)]) == 2
    assert capsys.readouterr().err == (f"error: {bad}: not an SDF file (nextpnr --sdf FILE "
                                       f"writes one)\n")
    assert main([str(sdf), "--freq", "0"]) == 2
    assert capsys.readouterr().err == "error: --freq must be positive, not 0\n"
    assert main([str(tmp_path / "none.sdf")]) == 2
    assert "error:" in capsys.readouterr().err


def test_what_make_timing_records(sdf):
    assert failing_kinds(sdf, 250.0) == {
        "endpoints": 4, "failing": 3, "worst_slack_ps": -1071.0,
        "kinds": [["c_#_#.node_#_#.h", "c_#_#.node_#_#.changed", 2],
                  ["c_#_#.node_#_#.h", "$out[#]_FF", 1]]}
