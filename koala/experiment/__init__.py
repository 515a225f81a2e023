"""The Koala experiment of Simonin, Diard and Bessière (IROS 2005), reproduced in the simulator.

:func:`koala.experiment.reproduce.reproduce` runs every phase and writes the
report; each phase is a small module that can be run on its own:
:mod:`.sensor` (1, supervised sensor model), :mod:`.exploration` (2, random
exploration and localisation), :mod:`.prediction` (3, lagged learning of the
prediction term), :mod:`.trials` (4, turn to a goal, behaviours, coverage),
:mod:`.hierarchy` (5, the hierarchy of maps). The run's measures are frozen
values (:mod:`.results`) from which :mod:`.report` writes report.md and
:mod:`.figures` draws the figures; :mod:`.config` holds its settings.
"""

from koala.experiment.config import ExperimentConfig

__all__ = ["ExperimentConfig"]
