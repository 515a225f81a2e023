"""Structure from data: a DAG and its tables learned from complete discrete data (:mod:`.learner`), and the
decomposable scores that compare structures (:mod:`.scores`)."""

from .learner import METHODS, PRIORS, Structure, StructureConfig, learn_structure, parse_arc
from .scores import SCORES, NetworkScore, Scoring, network_score

__all__ = ["METHODS", "PRIORS", "SCORES", "NetworkScore", "Scoring", "Structure", "StructureConfig",
           "learn_structure", "network_score", "parse_arc"]
