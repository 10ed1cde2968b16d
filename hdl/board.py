"""The design on a board you can buy: clock, reset, LEDs, the UART bridge to the host.

:class:`LinkedTop` is the whole design (:class:`hdl.top.HarmonicTop`) behind the UART bridge
(:class:`hdl.uart.UartBridge`), with a serial line instead of the host bus: the cocotb bench
of ``sim/hardware/testbench_uart.py`` simulates it and :class:`BoardTop` puts it on a board.

:class:`BoardTop` elaborates for an ``amaranth-boards`` platform: the board's oscillator drives
the design directly, or through an ECP5 ``EHXPLLL`` when the board's clock differs from it;
reset is held while the PLL is unlocked, for a power-on count, and while the reset button is
pressed; eight LEDs show the run's state (:data:`LEDS`).

:data:`BOARDS` holds the boards ``harmonic build --board NAME`` knows, each with the
configuration chosen for its part (``docs/board.md`` says how it was chosen and measured).
"""


from dataclasses import dataclass

from amaranth.hdl import ClockDomain, ClockSignal, Instance, Module, Signal
from amaranth.lib import io, wiring
from amaranth.lib.cdc import ResetSynchronizer
from amaranth.lib.wiring import In, Out
from amaranth_boards.ulx3s import ULX3S_85F_Platform

from hdl.control import STATUS
from hdl.params import HarmonicConfig
from hdl.top import HarmonicTop
from hdl.uart import UartBridge

__all__ = ["LinkedTop", "BoardSpec", "BOARDS", "BoardTop", "LEDS", "pll_dividers",
           "clocks_per_bit", "SIM_CLOCKS_PER_BIT", "SIM_TIMEOUT"]

#: What the LEDs show, LED 0 first.
LEDS = ("running", "complete", "incomplete", "rising", "stuck seen", "UART activity",
        "last frame refused", "heartbeat")

#: The simulated link (``harmonic simulate --link uart``): a fast line, so that a run's host
#: traffic takes few clocks, and a timeout of 40 bit times (the testbench sends frames
#: without gaps).
SIM_CLOCKS_PER_BIT = 4
SIM_TIMEOUT = 40 * SIM_CLOCKS_PER_BIT

#: Baud rate error the bridge accepts (clock / baud rounded to whole clocks).
BAUD_TOLERANCE = 0.02


def clocks_per_bit(clock_hz: float, baud: int) -> int:
    """Clock cycles per UART bit; refuses a baud rate the clock cannot make within 2 %."""
    n = round(clock_hz / baud)
    if n < 4 or abs(clock_hz / n - baud) / baud > BAUD_TOLERANCE:
        raise ValueError(f"a {clock_hz / 1e6:g} MHz clock cannot make {baud} baud within "
                         f"{BAUD_TOLERANCE:.0%}")
    return n


class LinkedTop(wiring.Component):
    """The design with the UART bridge on its host bus.

    Parameters
    ----------
    config : HarmonicConfig
    clocks_per_bit : int
        Clock frequency / baud rate.
    timeout : int
        Clocks of silence that end a frame (:class:`hdl.uart.UartBridge`).
    cluster_module : str, optional
        As :class:`hdl.top.HarmonicTop`.

    Members
    -------
    rx : In(1)
        Serial line from the host.
    tx : Out(1)
        Serial line to the host.
    status : Out(2)
        The control's state (``hdl.control.STATUS``).
    rising, stuck_any : Out(1)
        The control's phase and its stuck flag.
    activity, fault : Out(1)
        The bridge's (:class:`hdl.uart.UartBridge`).
    """

    rx: In(1, init=1)
    tx: Out(1, init=1)
    status: Out(2)
    rising: Out(1)
    stuck_any: Out(1)
    activity: Out(1)
    fault: Out(1)

    def __init__(self, config: HarmonicConfig, clocks_per_bit: int, timeout: int, *,
                 cluster_module: str | None = None):
        self.config = config
        self.design = HarmonicTop(config, cluster_module=cluster_module)
        self.bridge = UartBridge(config, clocks_per_bit, timeout)
        super().__init__()

    def elaborate(self, platform):
        m = Module()
        m.submodules.design = design = self.design
        m.submodules.bridge = bridge = self.bridge
        wiring.connect(m, bridge.bus, design.bus)
        # The host interface's status inputs are the control's outputs, read here for LEDs.
        host = design.host
        m.d.comb += [
            bridge.rx.eq(self.rx), self.tx.eq(bridge.tx),
            self.status.eq(host.status), self.rising.eq(host.rising),
            self.stuck_any.eq(host.stuck_any),
            self.activity.eq(bridge.activity), self.fault.eq(bridge.fault),
        ]
        return m


@dataclass(frozen=True)
class BoardSpec:
    """A board ``harmonic build`` knows.

    Parameters
    ----------
    name : str
        ``--board`` value.
    platform : type
        The ``amaranth-boards`` platform class.
    part, package : str
        The FPGA, as nextpnr and the report name it.
    oscillator_mhz : float
        The board's clock input (the platform's default clock).
    clock_mhz : float
        The design's clock (a PLL makes it when it differs from the oscillator).
    baud : int
        UART baud rate of the host link.
    config : HarmonicConfig
        The configuration chosen for the part.
    timeout_ms : float
        Silence that ends a frame on the bridge.
    program : str
        How to load the bitstream (``{bit}`` is its path).
    """

    name: str
    platform: type
    part: str
    package: str
    oscillator_mhz: float
    clock_mhz: float
    baud: int
    config: HarmonicConfig
    timeout_ms: float = 2.0
    program: str = "openFPGALoader -b ulx3s {bit}"

    @property
    def clocks_per_bit(self) -> int:
        return clocks_per_bit(self.clock_mhz * 1e6, self.baud)

    @property
    def timeout_clocks(self) -> int:
        return round(self.timeout_ms * 1e3 * self.clock_mhz)


#: Boards by ``--board`` name. The ULX3S's LFE5U-85F: the largest array built, routed and
#: timed here (24x36, 48 clusters: 62.7 MHz against the 25 MHz oscillator, 30 minutes of
#: build), 2x2 blocks at the paper's pmax. 36x54 fits the part's LUT4s and DP16KDs but
#: nextpnr does not route it (docs/board.md).
BOARDS = {
    "ulx3s-85f": BoardSpec(
        name="ulx3s-85f", platform=ULX3S_85F_Platform, part="LFE5U-85F", package="CABGA381",
        oscillator_mhz=25.0, clock_mhz=25.0, baud=1_000_000,
        config=HarmonicConfig(array=(24, 36), cluster=(3, 6), blocks=(2, 2), pmax=255)),
}


def pll_dividers(fin_mhz: float, fout_mhz: float) -> tuple[int, int, int, float]:
    """ECP5 ``EHXPLLL`` dividers for ``fout`` from ``fin``, feedback from CLKOP.

    Returns ``(CLKI_DIV, CLKFB_DIV, CLKOP_DIV, achieved MHz)``: the closest output whose
    phase detector (3.125 .. 400 MHz) and VCO (400 .. 800 MHz) are in the data sheet's range.
    """
    best = None
    for refdiv in range(1, 129):
        fpfd = fin_mhz / refdiv
        if not 3.125 <= fpfd <= 400:
            continue
        for fbdiv in range(1, 81):
            fout = fpfd * fbdiv
            for opdiv in range(1, 129):
                if 400 <= fout * opdiv <= 800:
                    err = abs(fout - fout_mhz)
                    if best is None or err < best[0]:
                        best = (err, refdiv, fbdiv, opdiv, fout)
                    break
    if best is None or best[0] > 0.01 * fout_mhz:
        raise ValueError(f"no ECP5 PLL setting makes {fout_mhz:g} MHz from {fin_mhz:g} MHz")
    _, refdiv, fbdiv, opdiv, fout = best
    return refdiv, fbdiv, opdiv, fout


class BoardTop(wiring.Component):
    """The design on a board (:class:`BoardSpec`): elaborate with its platform.

    Parameters
    ----------
    spec : BoardSpec
    cluster_module : str, optional
        As :class:`hdl.top.HarmonicTop` (the cluster's Verilog is then added to the platform).
    """

    def __init__(self, spec: BoardSpec, *, cluster_module: str | None = None):
        if not isinstance(spec, BoardSpec):
            raise TypeError(f"spec must be a BoardSpec, not {spec!r}")
        self.spec = spec
        self.linked = LinkedTop(spec.config, spec.clocks_per_bit, spec.timeout_clocks,
                                cluster_module=cluster_module)
        super().__init__({})

    def elaborate(self, platform):
        m = Module()
        spec = self.spec
        # -- clock and reset ------------------------------------------------------------------
        m.submodules.osc_buffer = osc_buffer = io.Buffer(
            "i", platform.request(platform.default_clk, 0, dir="-"))
        osc = osc_buffer.i
        m.domains.sync = ClockDomain("sync")
        locked = Signal()
        if spec.clock_mhz == spec.oscillator_mhz:
            m.d.comb += [ClockSignal("sync").eq(osc), locked.eq(1)]
        else:
            refdiv, fbdiv, opdiv, fout = pll_dividers(spec.oscillator_mhz, spec.clock_mhz)
            clk = Signal()
            m.submodules.pll = Instance(
                "EHXPLLL",
                a_FREQUENCY_PIN_CLKI=f"{spec.oscillator_mhz:g}",
                a_FREQUENCY_PIN_CLKOP=f"{fout:g}",
                a_ICP_CURRENT="12", a_LPF_RESISTOR="8", a_MFG_ENABLE_FILTEROPAMP="1",
                a_MFG_GMCREF_SEL="2",
                p_PLLRST_ENA="DISABLED", p_INTFB_WAKE="DISABLED", p_STDBY_ENABLE="DISABLED",
                p_DPHASE_SOURCE="DISABLED", p_OUTDIVIDER_MUXA="DIVA", p_CLKOP_ENABLE="ENABLED",
                p_CLKI_DIV=refdiv, p_CLKFB_DIV=fbdiv, p_CLKOP_DIV=opdiv,
                p_CLKOP_CPHASE=opdiv - 1, p_CLKOP_FPHASE=0, p_FEEDBK_PATH="CLKOP",
                i_CLKI=osc, i_CLKFB=clk, i_RST=0, i_STDBY=0, i_PHASESEL0=0,
                i_PHASESEL1=0, i_PHASEDIR=0, i_PHASESTEP=0, i_PHASELOADREG=0,
                i_PLLWAKESYNC=0, i_ENCLKOP=0, o_CLKOP=clk, o_LOCK=locked)
            m.d.comb += ClockSignal("sync").eq(clk)
            platform.add_clock_constraint(clk, fout * 1e6)
        # Power-on count in a domain without reset, so it runs while "sync" is held.
        m.domains.por = ClockDomain("por", reset_less=True)
        m.d.comb += ClockSignal("por").eq(ClockSignal("sync"))
        por = Signal(16)
        with m.If(~por.all()):
            m.d.por += por.eq(por + 1)
        m.submodules.button = button = io.Buffer("i", platform.request("button_fire", 0,
                                                                        dir="-"))
        m.submodules.reset_sync = ResetSynchronizer(~locked | ~por.all() | button.i,
                                                    domain="sync")

        # -- the design, the serial line, the LEDs --------------------------------------------
        m.submodules.linked = linked = self.linked
        uart = platform.request("uart", 0, dir="-")
        m.submodules.uart_rx = uart_rx = io.Buffer("i", uart.rx)
        m.submodules.uart_tx = uart_tx = io.Buffer("o", uart.tx)
        m.d.comb += [linked.rx.eq(uart_rx.i), uart_tx.o.eq(linked.tx)]
        heartbeat = Signal(range(int(spec.clock_mhz * 1e6)))
        m.d.sync += heartbeat.eq(heartbeat + 1)
        shown = [linked.status == STATUS["running"], linked.status == STATUS["complete"],
                 linked.status == STATUS["incomplete"], linked.rising,
                 linked.stuck_any, linked.activity, linked.fault, heartbeat[-1]]
        for i, value in enumerate(shown):
            m.submodules[f"led_{i}"] = led = io.Buffer("o", platform.request("led", i, dir="-"))
            m.d.comb += led.o.eq(value)
        return m
