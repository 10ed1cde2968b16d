"""``python -m sim.report``: see :func:`sim.report.main`."""

from sim.report import main

raise SystemExit(main())
