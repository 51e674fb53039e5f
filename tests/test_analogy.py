"""Analogues (learning/analogy.py): an action no trace shows, read through a shown one with the same M~ lists."""

from __future__ import annotations

from concretize.learning.analogy import analogues
from concretize.planning.backends import BuiltinPlanner
from concretize.planning.plan_evaluation import evaluate_plan
from concretize.robust.bets import UNDEMONSTRATED
from concretize.strips.pddl_io import parse_domain_text

from helpers import learned_configuration, paper_and_safe_plans

PLANNER = BuiltinPlanner()

# Carts: `push` and `shove` are the same action in every list under the renaming ?c -> ?d,
# ?x -> ?y (their types differ); `lift` has the same lists but an equality more; `pull`'s lists
# differ from all of them.
CARTS = """(define (domain carts) (:requirements :strips :typing :equality)
  (:types cart dolly - vehicle spot)
  (:predicates (at ?v - vehicle ?s - spot) (free ?s - spot))
  (:action push :parameters (?c - cart ?x - spot ?z - spot) :precondition (and (at ?c ?x) (free ?z))
     :effect (and (at ?c ?z) (not (at ?c ?x)) (free ?x) (not (free ?z))))
  (:action shove :parameters (?z - spot ?d - dolly ?y - spot) :precondition (and (free ?z) (at ?d ?y))
     :effect (and (not (free ?z)) (at ?d ?z) (not (at ?d ?y)) (free ?y)))
  (:action lift :parameters (?d - dolly ?y - spot ?z - spot) :precondition (and (at ?d ?y) (free ?z)
     (not (= ?y ?z))) :effect (and (at ?d ?z) (not (at ?d ?y)) (free ?y) (not (free ?z))))
  (:action pull :parameters (?d - dolly ?y - spot ?z - spot) :precondition (and (at ?d ?z) (free ?y))
     :effect (and (at ?d ?z) (not (at ?d ?y)) (free ?y) (not (free ?z)))))"""


def test_analogues_are_renamings_of_the_lists():
    domain = parse_domain_text(CARTS)
    found = {a.operator: a for a in analogues(domain, {"push"})}
    assert sorted(found) == ["lift", "shove"]  # pull: its lists differ
    assert (found["shove"].source, found["shove"].inverse) == ("push", False)
    assert dict(found["shove"].renaming) == {"?c": "?d", "?x": "?y", "?z": "?z"}
    # lift has an equality more, so it is not push again; but it moves a vehicle back: an inverse.
    assert (found["lift"].inverse, dict(found["lift"].renaming)) == (True, {"?c": "?d", "?x": "?z", "?z": "?y"})
    assert analogues(domain, {"push", "shove", "lift", "pull"}) == []
    assert all(a.inverse for a in analogues(domain, {"lift"}))  # nothing repeats lift's lists with its equality


# `drop` undoes `grab` (adds what it deletes, deletes what it adds, applies right after it);
# `toss` adds the same but also needs the place to be clean, which `grab` does not leave behind.
HANDS = """(define (domain hands) (:requirements :strips)
  (:predicates (at ?o ?p) (here ?p) (empty) (clean ?p))
  (:action grab :parameters (?o ?p) :precondition (and (at ?o ?p) (here ?p) (empty))
     :effect (and (not (at ?o ?p)) (not (empty))))
  (:action drop :parameters (?p ?o) :precondition (and (here ?p)) :effect (and (at ?o ?p) (empty)))
  (:action toss :parameters (?o ?p) :precondition (and (here ?p) (clean ?p)) :effect (and (at ?o ?p) (empty))))"""


def test_an_inverse_needs_and_ends_what_its_source_makes():
    domain = parse_domain_text(HANDS)
    [drop] = analogues(domain, {"grab"})
    assert (drop.operator, drop.source, drop.inverse) == ("drop", "grab", True)
    assert dict(drop.renaming) == {"?o": "?o", "?p": "?p"}
    held = parse_domain_text(HANDS.replace("(clean ?p))", "(clean ?p) (held ?o))", 1).replace(
        ":effect (and (not (at ?o ?p)) (not (empty))))", ":effect (and (not (at ?o ?p)) (not (empty)) (held ?o)))"))
    edits, widened = drop.edits(held, {"held": held.predicate("held")})
    assert [(op, part.label, str(atom)) for op, part, atom in edits] == [
        ("drop", "pre", "(held ?o)"),
        ("drop", "del", "(held ?o)"),
    ]
    assert widened == {}


def test_truck_only_logistics_learns_what_airplanes_do():
    # The traces drive only trucks. The candidate with (pred_1 ?pkg ?truck) says nothing about
    # airplanes; its completion reads load-airplane through load-truck, widening ?truck to vehicle,
    # so a plan can no longer unload a package from an airplane it was never loaded into.
    config, problems, result = learned_configuration("logistics-in-truck")
    binary = next(c for c in result.candidates if c.new_predicates[0].arity == 2)
    assert [str(e) for e in binary.unobserved] == [
        "del(unload-truck): (pred_1 ?pkg ?truck)",
        "add(load-airplane): (pred_1 ?pkg ?airplane)",
        "pre(unload-airplane): (pred_1 ?pkg ?airplane)",
        "del(unload-airplane): (pred_1 ?pkg ?airplane)",
    ]
    assert [p.types for p in binary.safe.predicate("pred_1").parameters] == [("package",), ("vehicle",)]
    test, paper, safe = paper_and_safe_plans(config, problems, result, "test03")
    assert [op for op, _ in paper.plan.steps] == ["unload-airplane"]  # the package teleports
    assert not evaluate_plan(config.complete, test, paper.plan, PLANNER).success_ge
    assert any(b.kind == UNDEMONSTRATED for b in paper.bets)
    assert safe.probability == 1.0 and safe.cost == 4
    assert evaluate_plan(config.complete, test, safe.plan, PLANNER).success_ge


def test_an_action_no_trace_shows_is_never_done_at_the_safe_end():
    """IPC grid from door traces: no trace used `pickup-and-loose`, which takes a key from a place as
    `pickup` (the maker of the new fact) does, and has no analogue. The paper's plan swaps keys with it at
    P = 1 and fails in M*; every safe completion never does it, so the safe plan does not. Logistics'
    `fly-airplane` moves airplanes, which no shown loading changes: it stays."""
    config, problems, result = learned_configuration("grid-hold-door")
    never = "pre(pickup-and-loose): (not (= ?curpos ?curpos))"
    assert all(never in [str(e) for e in c.contexts] for c in result.candidates)
    test, paper, safe = paper_and_safe_plans(config, problems, result, "test03")
    assert paper.probability == 1.0 and "pickup-and-loose" in [op for op, _ in paper.plan]
    assert not evaluate_plan(config.complete, test, paper.plan, PLANNER).success_ge
    assert "pickup-and-loose" not in [op for op, _ in safe.plan] and safe.probability < 1.0
    _, _, trucks = learned_configuration("logistics-in-truck")
    assert not any(e.operator == "fly-airplane" for c in trucks.candidates for e in c.contexts)


def test_the_analogues_c3_is_proved_by_the_learners_planner(monkeypatch):
    """The safe completion asks the learner's C3 planner (here `auto`) for the analogues' C3: one planner
    for the phase, made by its name and closed after it (before, the builtin A* whatever --planner said)."""
    from dataclasses import replace

    from concretize.api import learn
    from concretize.evaluation.configs import configuration, instances
    from concretize.planning import backends
    from concretize.traces.teacher import teacher_traces

    class Spy(BuiltinPlanner):
        solved = 0
        closed = False

        def solve(self, *args, **kwargs):
            Spy.solved += 1
            return super().solve(*args, **kwargs)

        def close(self) -> None:
            Spy.closed = True

    made: list[str] = []
    monkeypatch.setattr(backends, "make_planner", lambda name: made.append(name) or Spy())
    config = configuration("logistics-in-truck")
    problems = instances(config, PLANNER)
    incomplete, traces = teacher_traces(config.complete, frozenset(config.removed), problems.traces, PLANNER)
    result = learn(incomplete, traces, replace(config.settings("ss", time_limit=60), planner="auto"))
    assert made == ["auto"] and Spy.solved and Spy.closed
    binary = next(c for c in result.candidates if c.new_predicates[0].arity == 2)
    assert "add(load-airplane): (pred_1 ?pkg ?airplane)" in [str(e) for e in binary.unobserved]
