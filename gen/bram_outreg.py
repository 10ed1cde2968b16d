"""Block RAM output registers for the ECP5 timing estimate: the DP16KD's ``REGMODE OUTREG``.

Every RAM read of the design that feeds the fabric goes through a register first (the nodes'
port A word, ``READ_LATENCY = 2``; the border nodes' words; ``hdl/cluster.py``). Vendor tools
pack such a register into the block RAM's own output register (XST: the Virtex-4 RAMB16's
``DOA_REG``/``DOB_REG``; Diamond: the DP16KD's ``REGMODE``), which removes the RAM's slow
clock-to-out from the fabric's paths. Yosys maps every DP16KD with ``REGMODE NOREG`` (its
``brams_16kd.txt`` has no output-register option), so nextpnr-ecp5 would time each of those
reads as 5.5-5.8 ns of clock-to-out plus the route to the register, against 0.9 ns from the
output register (``DP16KD:REGMODE_*=OUTREG`` in Project Trellis' speed-6 timing data).

:func:`absorb_output_registers` does that packing on Yosys' JSON netlist, before nextpnr: a
port's data outputs move into the RAM's output register when every used output bit drives
exactly one flip-flop and nothing else, on the port's clock, without clock enable, reset or
set (``OCE`` 1 and ``RST`` 0 on the RAM, as Yosys leaves them). The flip-flop is removed and
the RAM drives its output net. The function is a timing model change only when those rules
hold, and the netlist keeps its behaviour cycle for cycle.
"""

from __future__ import annotations

from collections import defaultdict

__all__ = ["absorb_output_registers"]

RAM_TYPE = "DP16KD"
FF_TYPE = "TRELLIS_FF"
DATA_BITS = 18


def _param(cell: dict, name: str, default: str = "") -> str:
    # Yosys pads string parameters to whole bytes with spaces ("1 " for "1").
    return str(cell["parameters"].get(name, default)).strip()


def _sinks(module: dict) -> dict:
    """Net bit -> list of (cell name or None for a module port, port name) reading it."""
    sinks = defaultdict(list)
    for name, cell in module["cells"].items():
        directions = cell.get("port_directions", {})
        for port, bits in cell["connections"].items():
            if directions.get(port) != "output":
                for bit in bits:
                    if isinstance(bit, int):
                        sinks[bit].append((name, port))
    for port, info in module.get("ports", {}).items():
        if info["direction"] != "input":
            for bit in info["bits"]:
                if isinstance(bit, int):
                    sinks[bit].append((None, port))
    return sinks


def _plain_register(ff: dict, clock) -> bool:
    """A flip-flop on ``clock`` that loads its D input in every cycle and never resets."""
    conn = ff["connections"]
    return (ff["type"] == FF_TYPE and conn.get("CLK") == clock
            and _param(ff, "CLKMUX", "CLK") == "CLK"
            and (_param(ff, "CEMUX", "1") == "1" or conn.get("CE") == ["1"])
            and conn.get("LSR", ["0"]) == ["0"] and _param(ff, "LSRMUX", "LSR") == "LSR"
            and _param(ff, "REGSET", "RESET") == "RESET")


def absorb_output_registers(netlist: dict) -> dict:
    """Pack the registers behind DP16KD data outputs into ``REGMODE OUTREG`` (module docstring).

    Parameters
    ----------
    netlist : dict
        Yosys JSON netlist (``write_json``), changed in place.

    Returns
    -------
    dict
        ``{"ports": n, "registers": n, "ports_left": n}``: RAM ports switched to OUTREG,
        flip-flops removed, and RAM ports with used outputs that did not qualify.
    """
    ports = registers = left = 0
    for module in netlist.get("modules", {}).values():
        cells = module.get("cells", {})
        if not any(cell["type"] == RAM_TYPE for cell in cells.values()):
            continue
        sinks = _sinks(module)
        for cell in list(cells.values()):
            if cell["type"] != RAM_TYPE:
                continue
            conn = cell["connections"]
            for side in "AB":
                if _param(cell, f"REGMODE_{side}", "NOREG") != "NOREG":
                    continue
                outputs = [conn.get(f"DO{side}{i}", [None])[0] for i in range(DATA_BITS)]
                used = [(i, bit) for i, bit in enumerate(outputs)
                        if isinstance(bit, int) and sinks.get(bit)]
                if not used:
                    continue
                clock = conn.get(f"CLK{side}")
                packable = (_param(cell, f"CLK{side}MUX", f"CLK{side}") == f"CLK{side}"
                            and conn.get(f"OCE{side}") == ["1"]
                            and conn.get(f"RST{side}") == ["0"])
                regs = []
                for _i, bit in used:
                    readers = sinks[bit]
                    if (len(readers) != 1 or readers[0][0] is None
                            or readers[0][1] != "DI"
                            or not _plain_register(cells[readers[0][0]], clock)):
                        packable = False
                        break
                    regs.append(readers[0][0])
                if not packable:
                    left += 1
                    continue
                cell["parameters"][f"REGMODE_{side}"] = "OUTREG"
                for (i, _bit), reg in zip(used, regs):
                    conn[f"DO{side}{i}"] = list(cells[reg]["connections"]["Q"])
                    del cells[reg]
                ports += 1
                registers += len(regs)
    return {"ports": ports, "registers": registers, "ports_left": left}
