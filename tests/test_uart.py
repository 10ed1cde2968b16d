"""The UART bridge (``hdl/uart.py``) and its host side (``sim/hardware/uart.py``).

Framing and checksums in Python; the receiver, transmitter and the checksum's gates in
Amaranth's simulator; the whole design behind the bridge in cocotb + Icarus: every host-bus
operation round-trips, damaged frames are refused and reported and change nothing, and a
planning run through the UART is bit-exact with the golden model.
"""

import shutil

import numpy as np
import pytest
from amaranth.hdl import Module, Signal
from amaranth.sim import Simulator

from hdl.board import LinkedTop, clocks_per_bit, pll_dividers
from hdl.params import HarmonicConfig
from hdl.uart import (ANSWER_CHECKSUM, ANSWER_COMMAND, ANSWER_TIMEOUT, MAX_BURST, OP_READ,
                      OP_WRITE, UartBridge, UartRx, UartTx, crc8, crc8_step)
from sim import golden
from sim.golden import bignum
from sim.hardware import runner as S
from sim.hardware.uart import command_frame, frame_bytes, runs, traffic

icarus = pytest.mark.skipif(shutil.which("iverilog") is None,
                            reason="Icarus Verilog is missing: apt-get install iverilog")
CONFIG = HarmonicConfig(array=(3, 6), cluster=(3, 6), blocks=(1, 2), pmax=8)


# -- framing ------------------------------------------------------------------------------------
def test_crc8_check_value():
    # CRC-8 (poly 0x07, init 0): the catalogue's check value of "123456789".
    assert crc8(b"123456789") == 0xF4


def test_command_frame_layout():
    f = command_frame(OP_WRITE, 0x12345, [0xDEADBEEF, 1])
    assert f[:5] == bytes([OP_WRITE, 1, 0x45, 0x23, 0x01])
    assert f[5:13] == bytes.fromhex("efbeadde01000000")
    assert crc8(f[:-1]) == f[-1] and len(f) == 14
    assert command_frame(OP_READ, 7, 3) == bytes([OP_READ, 2, 7, 0, 0, crc8(bytes([OP_READ, 2,
                                                                                 7, 0, 0]))])


def test_command_frame_refuses_bad_counts():
    with pytest.raises(ValueError, match="1 to 256 words, not 0"):
        command_frame(OP_READ, 0, 0)
    with pytest.raises(ValueError, match="not 257"):
        command_frame(OP_WRITE, 0, [0] * (MAX_BURST + 1))


@pytest.mark.parametrize("addrs, want", [
    ([1, 2, 3, 7, 6, 8], [(1, 3), (7, 1), (6, 1), (8, 1)]),
    (list(range(MAX_BURST + 2)), [(0, MAX_BURST), (MAX_BURST, 2)]),
    ([], []),
], ids=["mixed", "longer-than-a-burst", "empty"])
def test_runs(addrs, want):
    assert runs(addrs) == want


# -- constructor checks ---------------------------------------------------------------------------
def test_checks():
    with pytest.raises(ValueError, match="clocks_per_bit must be an integer >= 4, not 3"):
        UartRx(3)
    with pytest.raises(ValueError, match="clocks_per_bit"):
        UartTx(2.5)
    with pytest.raises(TypeError, match="config must be a HarmonicConfig, not 'x'"):
        UartBridge("x", 8, 1000)
    with pytest.raises(ValueError, match=r"two byte times \(160 clocks\), not 100"):
        UartBridge(CONFIG, 8, 100)
    with pytest.raises(ValueError, match="cannot make 3000000 baud"):
        clocks_per_bit(25e6, 3_000_000)
    assert clocks_per_bit(25e6, 1_000_000) == 25


@pytest.mark.parametrize("fout", [25.0, 30.0, 40.0, 50.0])
def test_pll_dividers(fout):
    refdiv, fbdiv, opdiv, got = pll_dividers(25.0, fout)
    assert abs(got - fout) <= 0.01 * fout
    assert got == pytest.approx(25.0 / refdiv * fbdiv)
    assert 400 <= got * opdiv <= 800 and 25.0 / refdiv >= 3.125


def test_pll_dividers_refuse():
    with pytest.raises(ValueError, match="no ECP5 PLL setting makes 1000 MHz"):
        pll_dividers(25.0, 1000.0)


# -- Amaranth simulation: checksum gates, transmitter into receiver ------------------------------
def test_crc8_step_gates_match_reference():
    crc, byte, out = Signal(8), Signal(8), Signal(8)
    m = Module()
    m.d.comb += out.eq(crc8_step(crc, byte))
    rng = np.random.default_rng(1)
    cases = [(int(c), int(b)) for c, b in rng.integers(0, 256, size=(64, 2))]
    got = []

    async def bench(ctx):
        for c, b in cases:
            ctx.set(crc, c)
            ctx.set(byte, b)
            got.append(ctx.get(out))

    sim = Simulator(m)
    sim.add_testbench(bench)
    sim.run()
    assert got == [crc8(bytes([b]), c) for c, b in cases]


def test_tx_into_rx():
    n = 5
    m = Module()
    m.submodules.tx = tx = UartTx(n)
    m.submodules.rx = rx = UartRx(n)
    m.d.comb += rx.rx.eq(tx.tx)
    data = [0x00, 0xFF, 0xA5, 0x3C, 0x81]
    got = []

    async def bench(ctx):
        for byte in data:
            await ctx.tick().until(tx.ready)
            ctx.set(tx.data, byte)
            ctx.set(tx.valid, 1)
            await ctx.tick()
            ctx.set(tx.valid, 0)
            value, error = await ctx.tick().sample(rx.data, rx.error).until(rx.valid)
            got.append((value, error))

    sim = Simulator(m)
    sim.add_clock(1e-8)
    sim.add_testbench(bench)
    sim.run()
    assert got == [(b, 0) for b in data]


def test_linked_top_elaborates_with_ports():
    top = LinkedTop(CONFIG, 4, 160)
    assert set(top.signature.members) == {"rx", "tx", "status", "rising", "stuck_any",
                                          "activity", "fault"}


# -- cocotb: the design behind the bridge ---------------------------------------------------------
def _problem():
    free = np.ones(CONFIG.env_shape, dtype=bool)
    free[1, 2:10] = False
    return golden.prepare(free, [(11, 2)], CONFIG)


def rtl_run(checks):
    problem = _problem()
    hw = S.run_hardware(CONFIG, problem.const, problem.sat, decide=[(0, 0), (5, 2)],
                        sim="icarus", link="uart", bench={"checks": checks})
    return problem, hw


@icarus
def test_uart_bridge_and_planning_run():
    problem, hw = rtl_run(True)
    checks = hw["checks"]
    expected = checks.pop("expected")
    assert expected == {"flipped_code": ANSWER_CHECKSUM, "bad_crc_code": ANSWER_CHECKSUM,
                        "lost_code": ANSWER_TIMEOUT, "unknown_code": ANSWER_COMMAND,
                        "beyond_code": ANSWER_COMMAND}
    assert {k: checks[k] for k in expected} == expected
    assert {k: v for k, v in checks.items() if k not in expected} == {
        "id": True, "registers": True, "ram": True, "event": True, "not_applied": True,
        "after": True}
    # The whole run through the UART against the golden model, counters included.
    model, ref = S.golden_replay(CONFIG, problem, hw["events"])
    assert S.compare(CONFIG, model, ref, hw) == []
    assert np.array_equal(hw["values"], bignum.to_ints(ref.values))
    assert S.compare_decisions(hw["values"], hw["decisions"]) == []


@icarus
@pytest.mark.slow
def test_uart_long_bursts():
    _, hw = rtl_run("full")
    assert hw["checks"]["ram_long"] is True


def test_unknown_link_refused():
    problem = _problem()
    with pytest.raises(S.SimulationError, match="unknown link 'pci'"):
        S.run_hardware(CONFIG, problem.const, problem.sat, link="pci")


@pytest.mark.parametrize("op, count", [(OP_WRITE, 1), (OP_WRITE, 7), (OP_READ, 1),
                                       (OP_READ, MAX_BURST)])
def test_frame_bytes_match_the_frames(op, count):
    sent, received = frame_bytes(op, count)
    frame = command_frame(op, 0, [0] * count if op == OP_WRITE else count)
    assert sent == len(frame)
    assert received == (2 + 4 * count if op == OP_READ else 2)


def test_traffic_of_a_small_design():
    t = traffic(CONFIG, CONFIG.pmax)
    # Two map words (Sat, flag) per cluster and block at consecutive addresses: one command
    # per cluster and block; the values and flags of the two blocks of the one cluster are the 18
    # consecutive words 0 .. 17: one read command.
    assert t["load"]["commands"] == CONFIG.n_blocks * CONFIG.n_clusters == 2
    assert t["load"]["words"] == 2 * CONFIG.n_blocks * CONFIG.n_clusters
    assert t["read_values"]["commands"] == 1
    assert t["read_values"]["words"] == (CONFIG.pmax + 1) * CONFIG.n_blocks * CONFIG.n_clusters
