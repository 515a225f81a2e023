"""Phase 5 of ``koala reproduce``: the hierarchy of Bayesian maps the seed paper announces (Section V-B).

1. the light map (:mod:`.light`), learned while the robot runs the learned obstacle avoidance in a lamp room;
2. the superposition of the proximity and light maps (:mod:`.superposed`) and its joint-goal behaviours,
   measured against the single-map behaviours from the same seeded starts;
3. an abstraction over maps of three parts of the arena (:mod:`.places`) and an abstract behaviour that drives
   the robot to a chosen part.

:func:`run_hierarchy` runs all three and returns their results (a :class:`~koala.experiment.results.Hierarchy`)
and what the figures draw (:class:`~koala.experiment.hierarchy.run.HierarchyRuns`); :mod:`.report` writes the
report's section 7 from the results, :mod:`.figures` the figures.
"""

from koala.experiment.hierarchy.run import run_hierarchy

__all__ = ["run_hierarchy"]
