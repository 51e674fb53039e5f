"""The relaxed model test on random tiny domains (docs/search.md, "Imperfect teachers"): SS returns
exactly BF's weighted candidate set under the same relaxation, and both what an independent
reference returns: every model within the bounds judged from its PDDL by simulation and a
bounded optimal search, the fewest excused steps first, then the fewest new predicates and
edits. Half the cases have a step done twice in one trace (the diagnosis's proofs are checked
against the reference too).
"""

from __future__ import annotations

import random
from itertools import combinations

import pytest

from concretize.api import learn
from concretize.learning.modelspace import CandidateModel, ModelSpace
from concretize.learning.settings import LearnSettings
from concretize.planning.backends import BuiltinPlanner, Instance
from concretize.planning.execution import execute, plan_cost
from concretize.planning.grounding import ground
from concretize.strips.pddl_io import domain_to_pddl, parse_domain_text
from concretize.strips.plans import Plan
from concretize.traces.teacher import make_trace

from helpers import single_edits
from random_cases import draw_case

MAX_DRAWS = 100
BOUNDS = {"max_changes": 2, "init_facts": 0}


def _noisy_case(rng: random.Random):
    """(M~, traces, settings) with a relaxation, or None."""
    case = draw_case(rng)
    if case is None:
        return None
    incomplete, traces, settings = case
    settings.update(BOUNDS)
    i = rng.randrange(len(traces))
    t = traces[i]
    if rng.random() < 0.5 and t.plan.steps:
        k = rng.randrange(len(t.plan.steps))
        steps = (*t.plan.steps[: k + 1], *t.plan.steps[k:])
        traces = [*traces[:i], make_trace(t.name, incomplete, t.problem, Plan(steps)), *traces[i + 1 :]]
    kinds = [{"slack": 1}, {"unjustified": 1}, {"unjustified": 2}] + ([{"drop_traces": 1}] if len(traces) > 1 else [])
    settings.update(rng.choice(kinds))
    return incomplete, traces, settings


def _trace_level(domain, trace, settings: LearnSettings) -> int | None:
    """The fewest excused steps with which `domain` explains `trace` (None: it does not): the trace
    without them runs strictly to the goal and no plan is cheaper than its cost minus the slack."""
    planner = BuiltinPlanner()
    task = ground(domain, trace.problem)
    steps = [task.action(op, args) for op, args in trace.plan.steps]
    positive = [i for i, a in enumerate(steps) if a.cost > 0]
    for k in range(settings.unjustified + 1):
        for excused in combinations(positive, k):
            kept = [a for i, a in enumerate(steps) if i not in excused]
            if not execute(task, kept).strictly_valid:
                continue
            bound = plan_cost(kept) - settings.slack
            if bound <= 0 or planner.solve(Instance(domain, trace.problem), bound=bound).answer() is None:
                return k
    return None


def _reference(incomplete, traces, settings: LearnSettings) -> set:
    """Every model within the bounds judged independently; the candidates the relaxation defines."""
    space = ModelSpace(incomplete, settings.max_arity)
    models, level = {()}, {()}
    for _ in range(settings.max_changes):
        level = set().union(*(single_edits(space, k, settings.max_arity, settings.max_predicates) for k in level))
        models |= level
    judged = {}
    for key in models:
        domain = parse_domain_text(domain_to_pddl(CandidateModel(space, key).domain))
        levels = [_trace_level(domain, t, settings) for t in traces]
        if sum(v is None for v in levels) <= settings.drop_traces:
            judged[key] = sum(v for v in levels if v is not None)
    if not judged:
        return set()
    least = min(judged.values())  # the fewest excused steps in total (0 unless --unjustified)
    for sigma in range(1, settings.max_predicates + 1):
        fit = {k for k, v in judged.items() if v == least and len(k) <= sigma}
        if fit:
            cheapest = min(sum(len(e) for _, e in k) for k in fit)
            return {k for k in fit if sum(len(e) for _, e in k) == cheapest}
    return set()


# make test-fast runs 2 seeds (the reference judges every model: seconds a seed).
@pytest.mark.parametrize("seed", [s if s in (2, 3) else pytest.param(s, marks=pytest.mark.slow) for s in range(40)])
def test_relaxed_ss_equals_bf_and_the_reference(seed):
    rng = random.Random(1000 + seed)
    for _ in range(MAX_DRAWS):
        case = _noisy_case(rng)
        if case is None:
            continue
        incomplete, traces, settings = case
        bf = learn(incomplete, traces, LearnSettings(method="bf", **settings))
        if bf.candidates or bf.stats.unexplained:
            break
    else:
        pytest.fail(f"no draw in {MAX_DRAWS} with candidates or a proven finding")
    relaxed = LearnSettings(method="bf", **settings)
    expected = _reference(incomplete, traces, relaxed)
    if bf.stats.unexplained:  # the diagnosis's proof: no model within the bounds explains the traces
        assert expected == set()
        return
    assert bf.complete
    assert {c.model.key for c in bf.candidates} == expected
    ss = learn(incomplete, traces, LearnSettings(method="ss", **settings))
    assert ss.complete
    assert {c.model.key: pytest.approx(c.weight) for c in ss.candidates} == {
        c.model.key: c.weight for c in bf.candidates
    }
    needed = {c.model.key: (c.excused, c.set_aside) for c in bf.candidates}
    assert {c.model.key: (c.excused, c.set_aside) for c in ss.candidates} == needed
