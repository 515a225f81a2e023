"""Structure from data: a DAG and its tables learned from complete discrete data (:mod:`.learner`), and the
decomposable scores that compare structures (:mod:`.scores`, :mod:`.ranking`)."""

from .learner import METHODS, PRIORS, Structure, StructureConfig, learn_structure, parse_arc
from .ranking import Ranking, rank, structure_score
from .scores import SCORES, NetworkScore, Scoring, network_score

__all__ = ["METHODS", "PRIORS", "SCORES", "NetworkScore", "Ranking", "Scoring", "Structure", "StructureConfig",
           "learn_structure", "network_score", "parse_arc", "rank", "structure_score"]
