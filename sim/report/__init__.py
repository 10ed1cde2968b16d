"""The experiments of the paper, rerun: ``python -m sim.report --out DIR [--quick]``.

Runs every experiment of ``docs/report.md`` with the golden model (:mod:`sim.golden`) and its
cycle model (``hdl/params.py``), and writes ``DIR/report.md`` (a section per experiment: how it
was produced, tables, PNG figures, what it shows, and a summary of our numbers against the
paper's, :data:`sim.paper.PAPER`), ``DIR/report.json`` (every number) and the figures.
``--quick`` runs tiny sizes of every experiment (a pipeline check for CI, not a result);
``--only NAME,...`` runs some of them. Progress lines go to stderr.

One module per experiment, in the order of :data:`EXPERIMENTS`, each with ``run(ctx)``
returning a :class:`~sim.report.common.Section`; :mod:`~sim.report.common` holds the pieces
they are written with, :mod:`~sim.report.runs` the runs and map helpers they share,
:mod:`~sim.report.cycles` the cycle model's breakdown (:func:`cycle_model_table`) and its
check against the simulated hardware, :mod:`~sim.report.document` the writer.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from sim.paper import PAPER
from sim.report import (blocks, contraction, figure1, increasing, iterations, movingai,
                        precision, speed)
from sim.report.common import Context, log
from sim.report.cycles import cycle_model_table
from sim.report.document import write_report
from sim.report.runs import bfs_distance, first_free, min_bits

__all__ = ["main", "EXPERIMENTS", "PAPER", "cycle_model_table", "min_bits", "bfs_distance",
           "first_free"]

#: (name, experiment) in the order of the report. ``blocks`` runs before ``speed``, which
#: uses its fastest configurations (``Context.fastest_fitting``) when it ran.
EXPERIMENTS = [
    ("iterations", iterations.run),
    ("contraction", contraction.run),
    ("precision", precision.run),
    ("increasing", increasing.run),
    ("blocks", blocks.run),
    ("speed", speed.run),
    ("movingai", movingai.run),
    ("figure1", figure1.run),
]


def main(argv=None) -> int:
    """``python -m sim.report [--out DIR] [--quick] [--only NAME,...]``.

    Returns
    -------
    int
        0, or 2 with one line on stderr for an unknown experiment or an output folder that
        cannot be made.
    """
    ap = argparse.ArgumentParser(prog="python -m sim.report",
                                 description="Rerun the paper's experiments; write DIR/report.md, "
                                             "DIR/report.json and figures.")
    ap.add_argument("--out", default="build/report", metavar="DIR")
    ap.add_argument("--quick", action="store_true", help="tiny sizes of every experiment")
    ap.add_argument("--only", default=None, metavar="NAME,...",
                    help="run only these experiments (" + ", ".join(k for k, _ in EXPERIMENTS)
                    + ")")
    args = ap.parse_args(argv)
    out = Path(args.out)
    chosen = EXPERIMENTS
    if args.only:
        want = [w.strip() for w in args.only.split(",") if w.strip()]
        unknown = [w for w in want if w not in dict(EXPERIMENTS)]
        if unknown:
            print(f"python -m sim.report: unknown experiment {unknown[0]!r}", file=sys.stderr)
            return 2
        chosen = [(k, f) for k, f in EXPERIMENTS if k in want]
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        print(f"python -m sim.report: cannot create --out {out}: {exc.strerror}", file=sys.stderr)
        return 2
    ctx = Context(out=out, quick=args.quick)
    t_all = time.perf_counter()
    sections = []
    log(f"{'quick' if args.quick else 'full'} report into {out}")
    for i, (key, fn) in enumerate(chosen, 1):
        log(f"experiment {key} ({i}/{len(chosen)}) ...")
        t0 = time.perf_counter()
        s = fn(ctx)
        s.seconds = time.perf_counter() - t0
        sections.append(s)
        log(f"experiment {key}: {s.seconds:.1f} s")
    total = time.perf_counter() - t_all
    write_report(ctx, sections, total)
    log(f"wrote {out}/report.md and {out}/report.json in {total:.1f} s")
    return 0
