"""Exactness across planners: every C3 answer, and so every candidate set, is the same whichever
planner answers it (builtin A*, Fast Downward, SymK, the portfolio).

The C3 questions are those of random models on the random domains of test_random_domains
(the walks of test_optimality): each backend answers "a plan cheaper than the trace?" in the
model's own PDDL, and the answer must be the exhaustive search's; a plan found must be one.
"""

from __future__ import annotations

import random

import pytest

from concretize.api import learn
from concretize.learning.modelspace import ModelSpace
from concretize.learning.settings import LearnSettings
from concretize.planning import backends
from concretize.planning.backends import EnginePlanner, Instance, make_planner
from concretize.planning.fd import SymK
from concretize.planning.grounding import ground
from concretize.planning.outcome import Status
from concretize.strips.pddl_io import domain_to_pddl, parse_domain_text

from random_cases import cheapest_cost, first_case, random_models

PLANNERS = ("builtin", "fd", "symk")
ANSWERED = (1, 5)  # random cases whose C3 questions have both answers
TINY_TABLES = 64  # CUDD start tables that every search must grow (SymK's own start with 16 million)


@pytest.fixture(scope="module")
def planners():
    made = {name: make_planner(name) for name in PLANNERS}
    made["symk, tiny tables"] = EnginePlanner(SymK(cudd_nodes=TINY_TABLES))
    yield made
    for p in made.values():
        p.close()


@pytest.mark.parametrize("seed", ANSWERED)
def test_every_backend_gives_every_c3_answer_of_random_models_exactly(seed, planners):
    case = first_case(seed)
    if case is None:
        pytest.skip("no draw in 100 where the removal makes M~ fail")
    incomplete, traces, settings = case
    space = ModelSpace(incomplete, settings["max_arity"])
    asked = 0
    for model in random_models(space, random.Random(seed), 6, 3):
        domain = parse_domain_text(domain_to_pddl(model.domain))
        for trace in traces:
            task = ground(domain, trace.problem)
            truth = cheapest_cost(task, task.init, trace.cost)
            for name, planner in planners.items():
                outcome = planner.solve(Instance(domain, trace.problem), bound=trace.cost)
                assert outcome.status is (Status.NONE if truth is None else Status.PLAN), (name, model.key)
                if outcome.found is not None:
                    steps = [task.action(op, args) for op, args in outcome.found.steps]
                    assert sum(a.cost for a in steps) == outcome.found.cost == truth, name  # bounded, yet optimal
            asked += 1
    assert asked > 0


def test_the_random_questions_include_both_answers(planners):
    answers = set()
    for seed in ANSWERED:
        case = first_case(seed)
        if case is None:
            continue
        incomplete, traces, settings = case
        space = ModelSpace(incomplete, settings["max_arity"])
        for model in random_models(space, random.Random(seed), 6, 3):
            domain = parse_domain_text(domain_to_pddl(model.domain))
            for trace in traces:
                task = ground(domain, trace.problem)
                answers.add(cheapest_cost(task, task.init, trace.cost) is None)
    assert answers == {True, False}


SEARCHED = (21, 22)  # random cases whose C3 calls include searches: proofs, and refutations


@pytest.mark.slow
@pytest.mark.parametrize("planner", ["fd", "symk", "auto"])
def test_ss_and_bf_find_the_builtin_planners_candidates_with_every_backend(planner, monkeypatch):
    monkeypatch.setattr(backends, "AUTO_WORK", 0)  # auto: every search past its first expansion to the race
    monkeypatch.setattr(backends, "AUTO_MIN_EXPANSIONS", 0)
    searches = handed_over = refuted = 0
    for seed in SEARCHED:
        incomplete, traces, settings = first_case(seed)
        reference = learn(incomplete, traces, LearnSettings(method="bf", **settings))
        expected = {c.model.key: c.weight for c in reference.candidates}
        assert expected
        for method in ("ss", "bf"):
            result = learn(incomplete, traces, LearnSettings(method=method, planner=planner, **settings))
            assert result.complete
            assert {c.model.key: pytest.approx(c.weight) for c in result.candidates} == expected, (seed, method)
            searches += result.stats.c3.searches
            refuted += result.stats.c3.refuted
            handed_over += result.stats.c3.handed_over
    assert searches > refuted > 0
    assert handed_over > 0 if planner == "auto" else handed_over == 0
