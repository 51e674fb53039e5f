"""BF's enumeration: every canonical model of a cost exactly once, as whole levels of single edits give."""

from __future__ import annotations

import pytest

from concretize.data import data_path
from concretize.learning.enumeration import ModelEnumerator, parent
from concretize.learning.modelspace import ModelSpace, canonical_model, canonical_predicate, contradictory, pair_bit
from concretize.strips.model import Part
from concretize.strips.pddl_io import parse_domain, parse_domain_text

from helpers import DOMAINS, single_edits

SPACES = [
    # (domain file, max_arity, max_predicates, deepest level compared)
    (DOMAINS / "button.pddl", 2, 2, 3),  # declares :negative-preconditions: a fourth list of edits
    pytest.param(DOMAINS / "keys.pddl", 2, 2, 3, marks=pytest.mark.slow),
    (DOMAINS / "printer.pddl", 3, 1, 2),
    (DOMAINS / "coffee.pddl", 2, 3, 3),
    pytest.param(data_path("packing", "domain.pddl"), 2, 2, 3, marks=pytest.mark.slow),
]


@pytest.mark.parametrize("path,max_arity,max_predicates,depth", SPACES)
def test_levels_are_the_single_edit_closure(path, max_arity, max_predicates, depth):
    domain = parse_domain(path)
    if path.name == "button.pddl":
        domain = domain.without_predicates(frozenset({"pressed"}))
    space = ModelSpace(domain, max_arity)
    enum = ModelEnumerator(space, max_arity, max_predicates)
    level = {()}
    for cost in range(1, depth + 1):
        below = level
        level = set().union(*(single_edits(space, k, max_arity, max_predicates) for k in level))
        got = list(enum.level(cost))
        assert len(got) == len(set(got)), "a model met twice"
        assert set(got) == level
        assert all(parent(m) in below for m in got)


@pytest.mark.parametrize("path,max_arity,max_predicates,depth", [(DOMAINS / "keys.pddl", 2, 2, 3)])
def test_children_are_the_models_whose_parent_it_is(path, max_arity, max_predicates, depth):
    space = ModelSpace(parse_domain(path), max_arity)
    enum = ModelEnumerator(space, max_arity, max_predicates)
    for model in enum.level(2):
        for child in enum.children(model):
            assert parent(child) == model
            assert child == canonical_model(canonical_predicate(a, e) for a, e in child)


def test_extensions_are_the_children_with_the_list_of_their_new_edit():
    space = ModelSpace(parse_domain(DOMAINS / "keys.pddl"), 2)
    enum = ModelEnumerator(space, 2, 2)
    model = next(iter(enum.level(1)))
    children = list(enum.children(model))
    listed = list(enum.extensions(model))
    assert [c for c, _ in listed] == children
    for child, pair in listed:
        assert pair.bit_count() == 1
        added = set(e for _, es in child for e in es) - set(e for _, es in model for e in es)
        # the new edit's operator and list (widening may rewrite the old edits' bindings, never their lists)
        assert {pair_bit(op, part) for op, part, _ in added} >= {pair} or not added
    two = [c for c in children if len(c) == 2]
    assert [c for c, _ in enum.extensions(model, 2)] == two
    assert [c for c, _ in enum.extensions(model, 1)] == [c for c in children if len(c) == 1]


CONSTANTS = """(define (domain k) (:requirements :strips :typing) (:types t)
  (:constants c - t)
  (:predicates (p ?x - t))
  (:action a :parameters (?x - t) :precondition (p ?x) :effect (and))
  (:action b :parameters (?y - t) :precondition (and) :effect (p ?y)))"""


def test_with_constants_every_canonical_model_once():
    # (q ?x c) in a and (q c ?y) in b is a model no single edit reaches from a narrower one.
    space = ModelSpace(parse_domain_text(CONSTANTS), 2)
    enum = ModelEnumerator(space, 2, 1)
    level = {()}
    for cost in (1, 2):
        level = set().union(*(single_edits(space, k, 2, 1) for k in level))
        got = list(enum.level(cost))
        assert len(got) == len(set(got))
        assert all(m == canonical_model(canonical_predicate(a, e) for a, e in m) for m in got)
        assert level <= set(got)
    odd = canonical_model([canonical_predicate(2, [(0, 0, (0, -1)), (1, 1, (-1, 0))])])
    assert odd in got and odd not in level


NEGATIVE = CONSTANTS.replace(":strips :typing", ":strips :typing :negative-preconditions")


def test_negative_preconditions_every_canonical_model_once_and_none_contradictory():
    """With a fourth list: the walk holds the single-edit closure, each model once and canonical, each one's
    parent in the level below, none requiring an atom and its negation in one operator, neg edits in each."""
    space = ModelSpace(parse_domain_text(NEGATIVE), 2)
    assert space.parts == (Part.PRE, Part.ADD, Part.DEL, Part.NEG)
    enum = ModelEnumerator(space, 2, 2)
    level, previous = {()}, {()}
    for cost in (1, 2, 3):
        level = set().union(*(single_edits(space, k, 2, 2) for k in level))
        got = list(enum.level(cost))
        assert len(got) == len(set(got))
        assert all(m == canonical_model(canonical_predicate(a, e) for a, e in m) for m in got)
        assert not any(contradictory(edits) for m in got for _, edits in m)
        assert level <= set(got)
        assert all(parent(m) in previous for m in got)
        assert any(part == Part.NEG for m in got for _, edits in m for _, part, _ in edits)
        previous = set(got)
        if cost == 2:
            two = previous
    # (p ?x) required and required false by a: no model; in a 2-ary one with the arguments swapped: a model.
    contradiction = canonical_model([canonical_predicate(1, [(0, Part.PRE, (0,)), (0, Part.NEG, (0,))])])
    assert contradiction not in two
    mixed = canonical_model([canonical_predicate(2, [(1, Part.PRE, (0, -1)), (1, Part.NEG, (-1, 0))])])
    assert mixed in two
