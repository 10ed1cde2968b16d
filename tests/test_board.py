"""The board top (``hdl/board.py``) and the board commands (``gen/board.py``).

Fast: the platform's files (pins, clock constraint, PLL) without any tool, bad flags, the
serial transport refusing an answer that is not the bridge's. Behind ``-m board`` (``make
board``): a real bitstream of a small configuration with the PyPI tools, whose timing report
meets the board clock.
"""

import asyncio
from dataclasses import replace

import pytest

from gen import cli
from gen.board import build_board
from hdl.board import BOARDS, LEDS, BoardSpec, BoardTop
from hdl.emit import CLUSTER_MODULE, cluster_verilog
from hdl.params import HarmonicConfig
from sim.hardware.uart import LinkError, SerialPort, UartLink

SMALL = HarmonicConfig(array=(3, 6), cluster=(3, 6), blocks=(1, 2), pmax=16)
ULX3S = BOARDS["ulx3s-85f"]


def _files(spec: BoardSpec) -> dict:
    platform = spec.platform()
    platform.add_file(f"{CLUSTER_MODULE}.v", cluster_verilog(spec.config))
    plan = platform.prepare(BoardTop(spec, cluster_module=CLUSTER_MODULE), name="b")
    return plan.files


def test_board_files_pins_clock_and_pll():
    # A 40 MHz design clock: the PLL and its constraint, besides the board's pins.
    files = _files(replace(ULX3S, config=SMALL, clock_mhz=40.0))
    lpf = files["b.lpf"]
    for pin in ("G2", "M1", "L4", "B2", "H3"):  # clk25, UART rx/tx, LED 0 and LED 7
        assert f'SITE "{pin}"' in lpf
    assert "FREQUENCY PORT" in lpf and "25000000" in lpf
    assert "FREQUENCY NET" in lpf and "40000000" in lpf
    assert "EHXPLLL" in files["b.il"]
    assert len(LEDS) == 8


def test_board_spec_checks():
    with pytest.raises(TypeError, match="spec must be a BoardSpec"):
        BoardTop(SMALL)
    assert ULX3S.clocks_per_bit == 25 and ULX3S.part == "LFE5U-85F"
    c = ULX3S.config
    assert c.n_blocks * c.words_per_block <= 1024


@pytest.mark.parametrize("argv, message", [
    (["--board", "de10"], "--board 'de10': unknown board"),
    (["--board", "ulx3s-85f", "--clock", "1000"], "no ECP5 PLL setting makes 1000 MHz"),
    (["--board", "ulx3s-85f", "--baud", "3000000"], "cannot make 3000000 baud"),
    (["--board", "ulx3s-85f", "--array", "4x6"], "not a multiple of the cluster"),
    (["--board", "ulx3s-85f", "--array", "big"], "--array 'big': expected ROWSxCOLS"),
], ids=["board", "clock", "baud", "array", "array-text"])
def test_build_bad_flags(tmp_path, capsys, argv, message):
    out = tmp_path / "out"
    with pytest.raises(SystemExit) as exc:
        cli.main(["build", *argv, "--out", str(out)])
    err = capsys.readouterr().err.strip()
    assert exc.value.code == 2 and len(err.splitlines()) == 1 and message in err
    assert not out.exists()


def test_board_run_without_board(tmp_path, capsys, maps_dir):
    out = tmp_path / "out"
    with pytest.raises(SystemExit) as exc:
        cli.main(["board", "run", str(maps_dir / "two-rooms.txt"), "--port", "/dev/nonexistent",
                  "--out", str(out), "-q"])
    err = capsys.readouterr().err.strip()
    assert exc.value.code == 2 and "cannot open serial port /dev/nonexistent" in err
    assert len(err.splitlines()) == 1 and not out.exists()


def test_serial_link_refuses_an_echo():
    # pyserial's loop:// sends the command back: its first byte is not an OK answer.
    port = SerialPort("loop://", 1_000_000, 25e6)
    link = UartLink(port, answer_timeout_s=0.2, recovery_cycles=0)
    try:
        with pytest.raises(LinkError, match="answer code 0x57"):
            asyncio.run(link.write_many([(0x18, 5)]))
        assert link.stats.frames == 1
    finally:
        port.close()


@pytest.mark.board
def test_build_small_bitstream_meets_clock(tmp_path):
    spec = replace(ULX3S, config=HarmonicConfig(array=(6, 12), cluster=(3, 6), blocks=(1, 2),
                                                pmax=64))
    report = build_board(spec, tmp_path)
    assert (tmp_path / "harmonic_board.bit").stat().st_size == report["bitstream"]["bit_bytes"]
    assert report["bitstream"]["bit_bytes"] > 100_000
    assert report["meets_timing"] is True
    assert report["fmax_mhz"] >= spec.clock_mhz
    assert report["dp16kd"] >= spec.config.n_clusters
