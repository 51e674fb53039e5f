"""BF's count of a level (counting.py) is the number of canonical models the enumeration lists."""

from __future__ import annotations

from collections import Counter

import pytest

from concretize.data import data_path
from concretize.learning.counting import level_sizes, model_counts
from concretize.learning.enumeration import ModelEnumerator
from concretize.learning.modelspace import ModelSpace
from concretize.strips.pddl_io import parse_domain, parse_domain_text

from helpers import DOMAINS

CONSTANTS = """(define (domain k) (:requirements :strips :typing) (:types t)
  (:constants c d - t)
  (:predicates (p ?x - t))
  (:action a :parameters (?x - t) :precondition (p ?x) :effect (and))
  (:action b :parameters (?y ?z - t) :precondition (and) :effect (p ?y)))"""

# With negative preconditions (a fourth list, and no contradictory pre/neg pair) and constants.
NEGATIVE = CONSTANTS.replace(":strips :typing", ":strips :typing :negative-preconditions")

SPACES = [
    # (domain, max_arity, max_predicates, deepest level compared)
    (lambda: parse_domain(DOMAINS / "button.pddl").without_predicates(frozenset({"pressed"})), 2, 2, 3),
    (lambda: parse_domain_text(NEGATIVE), 2, 2, 3),
    pytest.param(lambda: parse_domain(data_path("ipc", "ferry", "domain.pddl")), 2, 2, 3, marks=pytest.mark.slow),
    (lambda: parse_domain(DOMAINS / "printer.pddl"), 3, 2, 3),
    (lambda: parse_domain(DOMAINS / "coffee.pddl"), 2, 3, 4),
    (lambda: parse_domain(DOMAINS / "keys.pddl"), 2, 2, 3),
    (lambda: parse_domain_text(CONSTANTS), 2, 2, 3),
    pytest.param(lambda: parse_domain_text(CONSTANTS), 3, 2, 3, marks=pytest.mark.slow),
    pytest.param(lambda: parse_domain(data_path("packing", "domain.pddl")), 2, 2, 3, marks=pytest.mark.slow),
]


@pytest.mark.parametrize("domain,max_arity,max_predicates,depth", SPACES)
def test_level_sizes_are_the_enumerated_counts(domain, max_arity, max_predicates, depth):
    enum = ModelEnumerator(ModelSpace(domain(), max_arity), max_arity, max_predicates)
    sizes = level_sizes(enum, depth)
    for cost in range(1, depth + 1):
        listed = Counter(len(m) for m in enum.level(cost))
        assert {n: sizes[n][cost] for n in range(max_predicates + 1) if sizes[n][cost]} == dict(listed)


def test_rovers_without_calibrated_has_the_count_bf_reported_by_listing():
    # BF listed 8,993,198 models on Rovers without `calibrated` (one predicate, arity <= 2,
    # at most 3 edits) before it counted them: M~ and every model of cost 1-3.
    from concretize.evaluation.configs import configuration
    from concretize.strips.model import Domain

    config = configuration("rovers-cal")
    incomplete: Domain = config.complete.without_predicates(config.removed)
    enum = ModelEnumerator(ModelSpace(incomplete, 2), 2, 1)
    sizes = level_sizes(enum, 3)
    assert 1 + sum(sizes[1][1:]) == 8_993_198


def test_multisets_of_predicates():
    # two predicates of cost 1 (a, b) and one of cost 2 (c): pairs by cost are
    # {aa, ab, bb} at 2, {ac, bc} at 3, {cc} at 4
    assert model_counts([0, 2, 1], 4, 2) == [0, 0, 3, 2, 1]
    assert model_counts([0, 2, 1], 4, 1) == [0, 2, 1, 0, 0]
    # three of cost 1 from two kinds: aaa, aab, abb, bbb
    assert model_counts([0, 2], 3, 3) == [0, 0, 0, 4]
