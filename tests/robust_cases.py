"""Cases shared by the robust-planning tests: small domains, candidate sets made by hand, the learned packing set."""

from __future__ import annotations

import functools
import random

from concretize.data import data_path
from concretize.learning.candidates import Candidate, CandidateSet
from concretize.learning.settings import LearnSettings
from concretize.planning.grounding import ground
from concretize.strips.model import Atom, Domain, Part, PredicateDef, TypedName
from concretize.strips.pddl_io import parse_domain, parse_problem

TRIP = """
(define (domain trip)
  (:requirements :strips :typing)
  (:types place)
  (:predicates (at ?p - place) (road ?a - place ?b - place) (charged) (rested))
  (:action charge :parameters () :precondition (and) :effect (and (charged)))
  (:action wait :parameters () :precondition (and) :effect (and (rested)))
  (:action move :parameters (?a - place ?b - place)
    :precondition (and (at ?a) (road ?a ?b)) :effect (and (at ?b) (not (at ?a)))))
"""


TRIP_PROBLEM = """
(define (problem go) (:domain trip)
  (:objects s g - place)
  (:init (at s) (road s g))
  (:goal (and (at g))))
"""


TOY = """
(define (domain toy)
  (:requirements :strips :typing)
  (:types obj)
  (:predicates (ready) (done ?o - obj) (used ?o - obj))
  (:action prep :parameters () :precondition (and) :effect (and (ready)))
  (:action work :parameters (?o - obj)
    :precondition (and (ready)) :effect (and (done ?o) (used ?o) (not (ready))))
  (:action wipe :parameters (?o - obj)
    :precondition (and (used ?o)) :effect (and (ready) (not (used ?o)))))
"""


TOY_PROBLEM = """
(define (problem two) (:domain toy)
  (:objects a b - obj)
  (:init)
  (:goal (and (done a) (done b))))
"""


REMOVED = frozenset({"not_fragile"})


def model(incomplete: Domain, edits, arity_types=(), name: str = "pred_1") -> Domain:
    """M~ plus one new predicate `name` and edits (operator, list label, argument names)."""
    pred = PredicateDef(name, tuple(TypedName(f"?a{i + 1}", (t,)) for i, t in enumerate(arity_types)))
    d = incomplete.with_predicate(pred)
    for op, part, args in edits:
        d = d.with_atom(op, Part[part.upper()], Atom(name, tuple(args)))
    return d


def candidate_set(incomplete: Domain, models: list[tuple[Domain, float]], init_facts: int = 0) -> CandidateSet:
    stored = [
        Candidate(
            domain=d,
            weight=w,
            new_predicates=tuple(p for p in d.predicates if not incomplete.has_predicate(p.name)),
            file=f"m{i + 1}",
        )
        for i, (d, w) in enumerate(models)
    ]
    return CandidateSet(incomplete, stored, settings=LearnSettings(init_facts=init_facts))


def grounded_worlds(ws):
    """Each world grounded on its own from its model's PDDL and completed start state: (tasks, the ground
    action labels of M~, per world its ground actions in that order)."""
    problem = ws.task.problem
    tasks = [
        ground(ws.models[w.model].domain, problem.with_init(problem.init | frozenset(ws.mu_atoms(w))))
        for w in ws.worlds
    ]
    labels = [(a.operator, a.args) for a in ws.task.actions]
    return tasks, labels, [[t.action(op, args) for op, args in labels] for t in tasks]


def random_model(rng: random.Random, incomplete: Domain) -> Domain:
    """M~ plus one new predicate, 0-ary or over one type, in 1 to 3 random lists."""
    typed = [op for op in incomplete.operators if op.parameters]
    arg_type = rng.choice(typed).parameters[0].types[0] if typed and rng.random() < 0.6 else None
    edits: list = []
    size = rng.randint(1, 3)
    while len(edits) < size:
        op = rng.choice(incomplete.operators)
        params = [p.name for p in op.parameters if p.types[0] == arg_type]
        if arg_type is None or params:
            edits.append((op.name, rng.choice(["pre", "pre", "add", "del"]), (rng.choice(params),) if params else ()))
    return model(incomplete, edits, (arg_type,) if arg_type else ())


TRIP_3 = TRIP_PROBLEM.replace("s g - place", "s m g - place").replace("(road s g)", "(road s g) (road s m) (road m g)")


@functools.cache
def learned_packing() -> tuple[Domain, CandidateSet]:
    """M* of the packing domain and the candidates learned from the demo's two traces (--init-facts 1)."""
    from concretize.api import learn
    from concretize.planning.backends import BuiltinPlanner
    from concretize.traces.teacher import teacher_traces

    complete = parse_domain(data_path("packing", "domain.pddl"))
    problems = [(n, parse_problem(data_path("packing", f"{n}.pddl"), complete)) for n in ("paper", "train2")]
    incomplete, traces = teacher_traces(complete, REMOVED, problems, BuiltinPlanner())
    result = learn(incomplete, traces, LearnSettings(init_facts=1))
    return complete, result
