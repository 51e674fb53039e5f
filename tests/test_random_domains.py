"""Theorem 4 on random tiny domains: SS returns exactly BF's weighted candidate set, and BF
what whole levels of single-edit successors return (the independent check of enumeration.py).

Each seed draws small typed STRIPS domains, one or two solvable problems each, removes
one or two predicates that no goal mentions, and learns from the teacher's traces with
random bounds (arity, predicates, unknown start facts). A seed's case is its first draw
where M~ fails the traces and BF finds candidates within the bounds, so every case
compares two non-empty candidate sets.
"""

from __future__ import annotations

import random

import pytest

from concretize.api import learn
from concretize.errors import ConcretizeError
from concretize.learning.modelspace import CandidateModel, ModelSpace
from concretize.learning.modeltest import ModelTester
from concretize.learning.settings import LearnSettings
from concretize.planning.backends import BuiltinPlanner, Instance
from concretize.strips.pddl_io import parse_domain_text, parse_problem_text
from concretize.traces.teacher import teacher_traces

from helpers import reference_bf


def _domain(rng: random.Random) -> tuple[str, list[str], list[tuple[str, list[str]]]]:
    """A domain whose operators tend to chain: each needs something another adds."""
    types = ["t1", "t2"][: rng.randint(1, 2)]
    preds = [(f"p{i}", [rng.choice(types) for _ in range(rng.randint(0, 2))]) for i in range(rng.randint(3, 5))]
    n_ops = rng.randint(2, 4)
    adds_of = [rng.sample(range(len(preds)), rng.randint(1, 2)) for _ in range(n_ops)]
    ops = []
    for j in range(n_ops):
        params = [rng.choice(types) for _ in range(rng.randint(1, 2))]

        def atom(i: int, params: list[str] = params) -> str | None:
            name, arg_types = preds[i]
            args = []
            for t in arg_types:
                fitting = [f"?x{k}" for k, pt in enumerate(params) if pt == t]
                if not fitting:
                    return None
                args.append(rng.choice(fitting))
            return f"({' '.join([name, *args])})"

        others = [i for k, a in enumerate(adds_of) if k != j for i in a]
        needs = rng.sample(others, min(len(others), rng.randint(0, 2))) if others else []
        pre = {a for a in map(atom, needs) if a}
        add = {a for a in map(atom, adds_of[j]) if a}
        delete = {a for a in (atom(rng.randrange(len(preds))) for _ in range(rng.randint(0, 1))) if a} - add
        ptext = " ".join(f"?x{k} - {t}" for k, t in enumerate(params))
        effect = " ".join(sorted(add)) + " " + " ".join(f"(not {a})" for a in sorted(delete))
        ops.append(
            f"(:action a{j} :parameters ({ptext}) :precondition (and {' '.join(sorted(pre))}) :effect (and {effect}))"
        )
    decl = " ".join(f"({n} {' '.join(f'?v{k} - {t}' for k, t in enumerate(ts))})" for n, ts in preds)
    header = f"(define (domain r) (:requirements :strips :typing) (:types {' '.join(types)})"
    text = f"{header} (:predicates {decl}) {' '.join(ops)})"
    return text, types, preds


def _problem(rng: random.Random, types: list[str], preds, i: int) -> str:
    objects = {t: [f"{t}o{k}" for k in range(rng.randint(1, 2))] for t in types}

    def atom() -> str:
        name, arg_types = rng.choice(preds)
        return f"({' '.join([name] + [rng.choice(objects[t]) for t in arg_types])})"

    init = sorted({atom() for _ in range(rng.randint(0, 3))})
    goal = sorted({atom() for _ in range(rng.randint(1, 2))})
    otext = " ".join(f"{' '.join(v)} - {t}" for t, v in objects.items())
    body = f"(:objects {otext}) (:init {' '.join(init)}) (:goal (and {' '.join(goal)}))"
    return f"(define (problem q{i}) (:domain r) {body})"


def _attempt(rng: random.Random):
    """One draw: (M~, traces, settings), or None if no problem is solvable, nothing is removable or M~ passes."""
    text, types, preds = _domain(rng)
    try:
        domain = parse_domain_text(text)
    except ConcretizeError:
        return None
    problems = []
    for i in range(rng.randint(1, 2)):
        try:
            problem = parse_problem_text(_problem(rng, types, preds, i), domain)
        except ConcretizeError:
            continue
        if BuiltinPlanner().solve(Instance(domain, problem)).answer() is not None:
            problems.append((f"q{i}", problem))
    if not problems:
        return None
    in_goals = {a.predicate for _, p in problems for a in p.goal}
    removable = [p.name for p in domain.predicates if p.name not in in_goals]
    if not removable:
        return None
    removed = frozenset(rng.sample(removable, min(len(removable), rng.randint(1, 2))))
    incomplete, traces = teacher_traces(domain, removed, problems, BuiltinPlanner())
    settings = {
        "max_arity": rng.randint(0, 2),
        "max_changes": 3,
        "max_predicates": rng.randint(1, 2),
        "init_facts": rng.randint(0, 1),
    }
    tester = ModelTester(ModelSpace(incomplete, settings["max_arity"]), traces)
    if all(o.passed for o in tester.test(CandidateModel(tester.space, ()))):
        return None  # M~ already explains the traces: nothing to learn
    return incomplete, traces, settings


MAX_DRAWS = 100


# make test-fast runs the first 6 seeds.
@pytest.mark.parametrize("seed", [s if s < 6 else pytest.param(s, marks=pytest.mark.slow) for s in range(60)])
def test_ss_equals_bf_on_a_random_domain(seed):
    rng = random.Random(seed)
    for _ in range(MAX_DRAWS):
        case = _attempt(rng)
        if case is None:
            continue
        incomplete, traces, settings = case
        bf = learn(incomplete, traces, LearnSettings(method="bf", **settings))
        assert bf.complete
        if bf.candidates:
            break
    else:
        pytest.fail(f"no draw in {MAX_DRAWS} where M~ fails and BF finds candidates")
    ss = learn(incomplete, traces, LearnSettings(method="ss", **settings))
    assert ss.complete
    assert {c.model.key: pytest.approx(c.weight) for c in ss.candidates} == {
        c.model.key: c.weight for c in bf.candidates
    }
    expected = reference_bf(incomplete, traces, LearnSettings(method="bf", **settings))
    assert ({c.model.key for c in bf.candidates}, bf.stats.models_searched) == expected
