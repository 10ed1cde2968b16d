"""Planning on a computed potential: the robots' paths, the planning job, its outputs.

- :mod:`~sim.planning.trajectory`: discrete ascent and the robot's continuous path;
- :mod:`~sim.planning.planner`: goal sets, starts, :func:`plan` and :class:`PlanResult`;
- :mod:`~sim.planning.outputs`: the one writer of ``summary.json``, ``potential.npz`` and
  the picture (:mod:`~sim.planning.plot`).
"""
