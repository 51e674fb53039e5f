"""Generous versus strict execution on hand-made cases."""

from __future__ import annotations

from concretize.planning.execution import execute, reaches_goal, unjustified_step
from concretize.planning.grounding import ground
from concretize.strips.pddl_io import parse_domain_text, parse_problem_text

DOMAIN = """
(define (domain switches)
  (:requirements :strips :typing)
  (:types light)
  (:predicates (on ?l - light) (off ?l - light) (power))
  (:action plug :parameters () :precondition (and) :effect (power))
  (:action turn_on :parameters (?l - light) :precondition (and (power) (off ?l))
     :effect (and (on ?l) (not (off ?l))))
  (:action toggle :parameters (?l - light) :precondition (and (on ?l))
     :effect (and (off ?l) (not (on ?l)) (on ?l))))
"""
PROBLEM = """
(define (problem p) (:domain switches) (:objects a b - light)
  (:init (off a) (off b)) (:goal (and (on a))))
"""


def _setup():
    domain = parse_domain_text(DOMAIN)
    problem = parse_problem_text(PROBLEM, domain)
    return ground(domain, problem)


def _steps(task, *labels):
    return [task.action(name, tuple(args)) for name, *args in labels]


def test_generous_execution_skips_inapplicable_steps():
    task = _setup()
    plan = _steps(task, ("turn_on", "a"), ("plug",), ("turn_on", "a"))
    run = execute(task, plan)
    assert run.skipped == (0,)  # the light cannot be turned on before the plug
    assert run.states[1] == run.states[0]  # GE: a skipped step leaves the state as it was
    assert run.reaches_goal and not run.strictly_valid


def test_strict_validity_needs_every_step_applicable():
    task = _setup()
    run = execute(task, _steps(task, ("plug",), ("turn_on", "a")))
    assert run.strictly_valid and run.first_skipped is None


def test_goal_missed_under_ge():
    task = _setup()
    assert not reaches_goal(task, _steps(task, ("turn_on", "a")))


def test_add_after_delete_keeps_the_atom():
    # toggle deletes and adds (on ?l): (s minus Del) plus Add leaves it true.
    task = _setup()
    run = execute(task, _steps(task, ("plug",), ("turn_on", "a"), ("toggle", "a")))
    on_a = 1 << task.fact_index[next(a for a in task.facts if str(a) == "(on a)")]
    assert run.final & on_a
    assert run.reaches_goal


def test_well_justification_finds_the_removable_step():
    task = _setup()
    plan = _steps(task, ("plug",), ("turn_on", "b"), ("turn_on", "a"))
    assert unjustified_step(task, plan) == 1  # turning on b is not needed
    assert unjustified_step(task, _steps(task, ("plug",), ("turn_on", "a"))) is None
