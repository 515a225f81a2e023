"""Bayesian maps and their operators.

A Bayesian map is a program with roles -- perception P, location L, next
location L', action A -- that answers localisation P(L | P), prediction
P(L' | A L) and behaviour P(A | L L') questions (:class:`BayesianMap`). The
operators are pure functions from maps to maps, whose results are ordinary
programs built of sub-question terms (terms that are questions to another
program): :func:`superpose` and :func:`abstract`. Specs declare roles in a
``map:`` section and operators in a ``compose:`` document; :class:`BayesFilter` keeps a map's belief over its
location step by step. See docs/operators.md.
"""

from .abstraction import abstract
from .filter import BayesFilter, ImpossiblePerception
from ..engine.structure import d_separated, independent_groups
from .roles import (Behaviour, MapError, Roles, behaviour_questions, goal_question, make_roles, named_question,
                    roles_of, with_roles)
from .subquestion import SubQuestionError, answers_of, question_form
from .superposition import superpose
from .view import BayesianMap

__all__ = [
    "BayesFilter", "BayesianMap", "Behaviour", "ImpossiblePerception", "MapError", "Roles", "SubQuestionError",
    "abstract", "answers_of", "behaviour_questions", "d_separated", "goal_question", "independent_groups",
    "make_roles", "named_question", "question_form", "roles_of", "superpose", "with_roles",
]
