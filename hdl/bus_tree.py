"""The control bus's register tree: a copy of the bus's registers next to every unit it feeds.

The control registers its bus once (:class:`hdl.control.Control`), but one register cannot
drive every node and RAM of the array at speed: with one net per strobe across the chip, the
``bit`` strobe's route alone was 7.8 ns of the 9.8 ns critical path at 12x18 (nextpnr-ecp5).
So every cluster, the border nodes and the decision window take the bus through a
:class:`BusStage` of their own, ``HarmonicConfig.BUS_TREE_STAGES`` registers deep: the
control's register then drives one flip-flop per unit, and each unit's copy drives only that
unit's nodes and RAM. Every unit sees the same strobes, ``BUS_TREE_STAGES`` cycles later
(``BUS_LATENCY = 1 + BUS_TREE_STAGES`` from the FSM, which the cycle model counts).

The copies are equal, and synthesis tools merge equal flip-flops (Yosys ``opt_merge``, XST's
equivalent register removal), which would rebuild the one chip-wide net. They carry
:data:`REPLICA_ATTRS`: XST keeps registers so marked, and the Yosys scripts of ``gen/`` put
``keep`` on the flip-flops behind such wires first (:data:`gen.timing.KEEP_REPLICAS`).
"""

from __future__ import annotations

from amaranth.hdl import Module, Signal
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from hdl.links import ControlBus
from hdl.params import HarmonicConfig

__all__ = ["REPLICA_ATTRS", "COUNTER_INPUTS", "delayed", "BusStage"]

#: Attribute of the registers that must not be merged with their equal copies. XST honours
#: it on a Verilog ``reg``; gen's Yosys scripts select the flip-flops it marks.
REPLICA_ATTRS = {"equivalent_register_removal": "no"}

#: Members of the bus that only the address counters read, and they sit at the control
#: (:func:`hdl.counters.attach_counters`): staged like the rest, but not marked, so a tool
#: may share or drop their copies.
COUNTER_INPUTS = ("base", "precision", "restart")


def delayed(m: Module, value, stages: int, *, name: str, replica: bool = False, init=None):
    """``value`` delayed by ``stages`` registers of ``m``'s sync domain.

    Parameters
    ----------
    m : Module
        Gets the registers.
    value : Value
        What to delay.
    stages : int
        Number of registers (0 returns ``value``).
    name : str
        Registers are named ``{name}_q{i}``.
    replica : bool
        Mark the registers with :data:`REPLICA_ATTRS` (copies that must stay copies).
    init : int, optional
        Value of the registers after reset (default: ``value``'s if it is a signal, else 0).

    Returns
    -------
    Value
        The last register (or ``value``).
    """
    if not isinstance(stages, int) or stages < 0:
        raise ValueError(f"stages must be a non-negative integer, not {stages!r}")
    for i in range(stages):
        # Reset like the control's own registers: a copy must not hand on, after the reset,
        # what it took before (an X in simulation, a write to an unknown address).
        reg = Signal.like(value, name=f"{name}_q{i}",
                          attrs=dict(REPLICA_ATTRS) if replica else {},
                          **({} if init is None else {"init": init}))
        m.d.sync += reg.eq(value)
        value = reg
    return value


class BusStage(wiring.Component):
    """One unit's copy of the control bus, ``config.BUS_TREE_STAGES`` cycles later.

    Parameters
    ----------
    config : HarmonicConfig

    Members
    -------
    i : In(ControlBus)
        The bus as the control drives it.
    o : Out(ControlBus)
        The same bus, every member delayed by ``config.BUS_TREE_STAGES`` cycles; all but
        :data:`COUNTER_INPUTS` through registers marked :data:`REPLICA_ATTRS`.
    """

    def __init__(self, config: HarmonicConfig):
        if not isinstance(config, HarmonicConfig):
            raise TypeError(f"config must be a HarmonicConfig, not {config!r}")
        self.config = config
        super().__init__({"i": In(ControlBus(config)), "o": Out(ControlBus(config))})

    def elaborate(self, platform):
        m = Module()
        bus = ControlBus(self.config)
        for (path, _, src), (_, _, dst) in zip(bus.flatten(self.i), bus.flatten(self.o)):
            name = "_".join(str(p) for p in path)
            m.d.comb += dst.eq(delayed(m, src, self.config.BUS_TREE_STAGES, name=name,
                                       replica=path[0] not in COUNTER_INPUTS))
        return m
