"""The relaxed model test on random tiny domains (docs/search.md, "Imperfect teachers"): SS returns
exactly BF's weighted candidate set under the same relaxation, and both what an independent
reference returns: every model within the bounds judged from its PDDL by simulation and a
bounded optimal search, the fewest excused steps first (with --cut-detours and --as-reached,
the first total of cut steps or of traces judged by their end, from one, that lets a model
pass; with --reorder, every model that passes with at most that many exchanges), then the
fewest new predicates and edits. Most cases have one trace made imperfect: a step done twice,
a detour of two steps through M~, a trace shown as the demonstration of a fact an early step
makes true, or two steps M~ cannot tell apart swapped (the diagnosis's proofs are checked
against the reference too).
"""

from __future__ import annotations

import random
from dataclasses import replace
from itertools import combinations

import pytest

from concretize.api import learn
from concretize.learning.modelspace import CandidateModel, ModelSpace
from concretize.learning.noise import detour_cuts, find_noise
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


def _loop(task, state: int):
    """Two ground actions of M~ that, from `state`, each change it and together bring it back (a detour), or None."""
    for a in task.actions:
        if state & a.pre != a.pre or state & a.pre_neg or a.cost <= 0:
            continue
        mid = (state & ~a.delete) | a.add
        for b in task.actions if mid != state else ():
            if mid & b.pre == b.pre and not mid & b.pre_neg and (mid & ~b.delete) | b.add == state:
                return (a.operator, a.args), (b.operator, b.args)
    return None


def _swaps(task, steps) -> list[tuple]:
    """Every order of `steps` with two different steps at most 3 apart exchanged that M~ (`task`) cannot tell
    from it: every step applicable, the same end state."""
    final = execute(task, [task.action(*s) for s in steps]).final
    out = []
    for k, j in combinations(range(len(steps)), 2):
        swapped = (*steps[:k], steps[j], *steps[k + 1 : j], steps[k], *steps[j + 1 :])
        run = execute(task, [task.action(*s) for s in swapped])
        if j - k <= 3 and steps[k] != steps[j] and run.strictly_valid and run.final == final:
            out.append(swapped)
    return out


def _noise(rng: random.Random, incomplete, t, kind: str):
    """The trace `t` made imperfect: a step done twice, a detour of two steps through M~, or shown as a
    demonstration of a fact an early step makes true for good (it goes on after that goal holds)."""
    steps = t.plan.steps
    states = execute(t.task, t.ground_plan).states
    k = rng.randrange(len(steps))
    if kind == "repeat":
        steps = (*steps[: k + 1], *steps[k:])
    elif kind == "detour" and (loop := _loop(t.task, states[k])):
        steps = (*steps[:k], *loop, *steps[k:])
    elif kind == "swap" and (swaps := _swaps(t.task, steps)):
        steps = rng.choice(swaps)
    elif kind == "after":  # shown as a demonstration of a fact that an early step makes true for good
        made = [x & ~states[0] & states[-1] for x in states[1:-1]]
        first = next((m for m in made if m), 0)
        if first:
            goal = (t.task.atoms_of(first & -first)[0],)
            return make_trace(t.name, incomplete, replace(t.problem, goal=goal), t.plan)
    return make_trace(t.name, incomplete, t.problem, Plan(steps))


FITS = {"detour": ("detour", {"cut_detours": True}), "after": ("after-goal", {"as_reached": 1})}
FITS["swap"] = ("", {"reorder": 1})


def _noisy_case(rng: random.Random, fitted: str = ""):
    """(M~, traces, settings) with a relaxation, or None. `fitted` ("detour", "after" or "swap"): that noise,
    relaxed by --cut-detours, --as-reached or --reorder 1, and named by the diagnosis (else None; a swap has
    no finding: it needs a swap M~ cannot tell)."""
    case = draw_case(rng)
    if case is None:
        return None
    incomplete, traces, settings = case
    settings.update(BOUNDS)
    i = rng.randrange(len(traces))
    t = traces[i]
    kind = fitted or rng.choice(["repeat", "detour", "after"])
    if (fitted or rng.random() < 0.7) and t.plan.steps:
        traces = [*traces[:i], _noise(rng, incomplete, t, kind), *traces[i + 1 :]]
    if fitted:
        finding, relaxation = FITS[kind]
        if kind == "swap":
            if traces[i].plan.steps == t.plan.steps:
                return None
        elif not any(f.kind == finding and f.trace == t.name for f in find_noise(traces, LearnSettings(**settings))):
            return None
        settings.update(relaxation)
        return incomplete, traces, settings
    kinds = [{"slack": 1}, {"slack_ratio": 0.5}, {"unjustified": 1}, {"unjustified": 2}, {"cut_detours": True}]
    kinds += [{"as_reached": 1}]
    kinds += [{"drop_traces": 1}, {"as_reached": 2}] if len(traces) > 1 else []
    settings.update(rng.choice(kinds))
    return incomplete, traces, settings


def _reached(incomplete, trace):
    """The trace's problem with its goal the M~ state its plan ends in (--as-reached), found by simulation."""
    task = ground(incomplete, trace.problem)
    final = execute(task, [task.action(op, args) for op, args in trace.plan.steps]).final
    return replace(trace.problem, goal=(*trace.problem.goal, *task.atoms_of(final)))


def _trace_level(domain, trace, settings: LearnSettings, cut: tuple[int, ...], reached, swaps) -> int | None:
    """The fewest excused steps (or 1: judged by its end state, or in another order) with which `domain` explains
    `trace` (None: it does not): the trace without them runs strictly to the goal and no plan is cheaper than its
    cost minus the slack. `cut`: the steps of its detour finding (--cut-detours); `reached`: its problem with the
    end state as its goal (--as-reached); `swaps`: its orders with one exchange M~ cannot tell (--reorder 1)."""
    planner = BuiltinPlanner()
    steps = trace.plan.steps
    task = ground(domain, trace.problem)
    positive = [i for i, s in enumerate(steps) if task.action(*s).cost > 0]
    tries = [(k, steps, e, trace.problem) for k in range(settings.unjustified + 1) for e in combinations(positive, k)]
    if settings.cut_detours and cut:
        tries.append((len(cut), steps, cut, trace.problem))
    if settings.as_reached:
        tries.append((1, steps, (), reached))
    if settings.reorder:
        tries += [(1, swapped, (), trace.problem) for swapped in swaps]
    for level, order, excused, problem in sorted(tries, key=lambda x: x[0]):
        task = ground(domain, problem)
        kept = [task.action(*s) for i, s in enumerate(order) if i not in excused]
        if not execute(task, kept).strictly_valid:
            continue
        bound = plan_cost(kept) - settings.slack_for(plan_cost(kept))
        if bound <= 0 or planner.solve(Instance(domain, problem), bound=bound).answer() is None:
            return level
    return None


def _reference(incomplete, traces, settings: LearnSettings) -> set:
    """Every model within the bounds judged independently; the candidates the relaxation defines."""
    space = ModelSpace(incomplete, settings.max_arity)
    models, level = {()}, {()}
    for _ in range(settings.max_changes):
        level = set().union(*(single_edits(space, k, settings.max_arity, settings.max_predicates) for k in level))
        models |= level
    cuts = detour_cuts(find_noise(traces, settings))
    reached = {t.name: _reached(incomplete, t) for t in traces}
    swaps = {t.name: _swaps(ground(incomplete, t.problem), t.plan.steps) for t in traces}
    most = settings.as_reached or settings.reorder  # traces judged by their end, or exchanges, in all
    judged = {}
    for key in models:
        domain = parse_domain_text(domain_to_pddl(CandidateModel(space, key).domain))
        levels = [_trace_level(domain, t, settings, cuts.get(t.name, ()), reached[t.name], swaps[t.name])
                  for t in traces]  # fmt: skip
        total = sum(v for v in levels if v is not None)
        if sum(v is None for v in levels) <= settings.drop_traces and (not most or total <= most):
            judged[key] = total
    if not judged:
        return set()
    tiers = None  # the totals that relax something, when the search starts at the first of them
    if settings.cut_detours and cuts:  # the totals some detours' steps sum to
        sums = {0}
        for cut in cuts.values():
            sums |= {x + len(cut) for x in sums}
        tiers = sorted(x for x in sums if x > 0)
    elif settings.as_reached:  # at most 1, 2, ... traces judged by their end
        tiers = range(1, settings.as_reached + 1)
    elif settings.reorder:  # one search: every model that passes with at most that many exchanges
        tiers = [settings.reorder]
    if tiers is not None:  # the first total with a model that passes with at most that much
        most = min((x for x in tiers if any(v <= x for v in judged.values())), default=None)
        pool = {k for k, v in judged.items() if most is not None and v <= most}
    else:  # the fewest excused steps (or traces judged by their end state) in total: 0 unless relaxed so
        least = min(judged.values())
        pool = {k for k, v in judged.items() if v == least}
    for sigma in range(1, settings.max_predicates + 1):
        fit = {k for k in pool if len(k) <= sigma}
        if fit:
            cheapest = min(sum(len(e) for _, e in k) for k in fit)
            return {k for k in fit if sum(len(e) for _, e in k) == cheapest}
    return set()


# make test-fast runs 2 seeds of each (the reference judges every model: seconds a seed).
@pytest.mark.parametrize("seed", [s if s in (2, 3) else pytest.param(s, marks=pytest.mark.slow) for s in range(40)])
def test_relaxed_ss_equals_bf_and_the_reference(seed):
    _check(random.Random(1000 + seed))


@pytest.mark.parametrize("seed", [s if s in (0, 1) else pytest.param(s, marks=pytest.mark.slow) for s in range(20)])
def test_a_cut_detour_or_a_trace_judged_by_its_end_ss_equals_bf_and_the_reference(seed):
    _check(random.Random(2000 + seed), "detour" if seed % 2 else "after")


@pytest.mark.parametrize("seed", [s if s in (0, 1) else pytest.param(s, marks=pytest.mark.slow) for s in range(20)])
def test_two_steps_swapped_under_reorder_ss_equals_bf_and_the_reference(seed):
    _check(random.Random(3000 + seed), "swap")


def _check(rng: random.Random, fitted: str = "") -> None:
    draws = MAX_DRAWS * (8 if fitted else 1)  # a tiny domain seldom has a detour of two steps
    for _ in range(draws):
        case = _noisy_case(rng, fitted)
        if case is None:
            continue
        incomplete, traces, settings = case
        bf = learn(incomplete, traces, LearnSettings(method="bf", **settings))
        if bf.candidates or bf.stats.unexplained:
            break
    else:
        pytest.fail(f"no draw in {draws} with candidates or a proven finding")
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
    needed = {c.model.key: (c.excused, c.set_aside, c.as_reached, c.reordered) for c in bf.candidates}
    assert {c.model.key: (c.excused, c.set_aside, c.as_reached, c.reordered) for c in ss.candidates} == needed
