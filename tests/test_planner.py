"""The builtin planner against Fast Downward and the IPC optima, its bounded mode, its heuristics.

Every problem of the domains in `DOMAINS` is solved by both planners (each within
10 s on the reference 2-core machine); unit-cost and action-cost (elevators)
domains are both covered. Independent checks on small tasks: exact goal distances
of whole state spaces bound the heuristics, and a plain uniform-cost search checks
the planner on randomly patched tasks, like the model search's edits.
"""

from __future__ import annotations

import heapq
import json
import random
from functools import cache

import pytest

from concretize.errors import PlannerError
from concretize.planning import heuristics
from concretize.planning.astar import astar, relevant_actions
from concretize.planning.backends import BuiltinPlanner, FastDownwardPlanner, Instance, PlanResult
from concretize.planning.execution import execute
from concretize.planning.grounding import ground
from concretize.planning.search_problem import SearchProblem
from concretize.strips.pddl_io import parse_domain, parse_problem, parse_problem_text

from conftest import IPC, ipc

DOMAINS = (
    "blocksworld",
    "childsnack",
    "elevators",
    "ferry",
    "gold-miner",
    "rovers",
    "spanner",
    "tpp",
    "transport",
    "visitall",
)
ACTION_COSTS = {"elevators"}
HEURISTICS = ("blind", "hmax", "lmcut")


INDEX = json.loads((IPC / "index.json").read_text())
CASES = [(d, p["file"]) for d in DOMAINS if d in INDEX for p in INDEX[d]["problems"]]


def _ids(case: tuple[str, str]) -> str:
    return f"{case[0]}/{case[1].removesuffix('.pddl')}"


# make test-fast runs the first problem of each domain but elevators (seconds each; the others take tenths).
FAST = {(d, problems[0]["file"]) for d, problems in ((d, INDEX[d]["problems"]) for d in DOMAINS if d in INDEX)}
FAST -= {c for c in FAST if c[0] == "elevators"}
MARKED = [c if c in FAST else pytest.param(c, marks=pytest.mark.slow) for c in CASES]


@cache
def _domain(name: str):
    return parse_domain(ipc(name))


@cache
def _instance(name: str, file: str) -> Instance:
    domain = _domain(name)
    return Instance(domain, parse_problem(ipc(name, file), domain))


def _optimum(name: str, file: str) -> int:
    return next(p["optimal_cost"] for p in INDEX[name]["problems"] if p["file"] == file)


@pytest.fixture(scope="module")
def fd():
    try:
        planner = FastDownwardPlanner()
    except PlannerError as exc:
        pytest.skip(str(exc))
    yield planner
    planner.close()


def _check_plan(inst: Instance, result: PlanResult) -> None:
    """The plan is strictly valid in the instance and costs what was reported."""
    task = inst.task
    steps = [task.action(op, args) for op, args in result.steps]
    assert execute(task, steps).strictly_valid
    assert sum(a.cost for a in steps) == result.cost


def test_the_selection_covers_unit_and_action_costs():
    assert len({d for d, _ in CASES}) >= 5
    for name in DOMAINS:
        assert _domain(name).has_action_costs == (name in ACTION_COSTS)


@pytest.mark.parametrize("case", MARKED, ids=_ids)
def test_optimal_cost_equals_fast_downward_and_the_ipc_optimum(case, fd):
    inst = _instance(*case)
    ours = BuiltinPlanner().solve(inst).answer()
    theirs = fd.solve(inst).answer()
    assert ours is not None and theirs is not None
    assert ours.cost == theirs.cost == _optimum(*case)
    _check_plan(inst, ours)
    _check_plan(inst, theirs)


@pytest.mark.parametrize("case", MARKED, ids=_ids)
def test_bounded_mode_agrees_with_fast_downward(case, fd):
    inst = _instance(*case)
    opt = _optimum(*case)
    builtin = BuiltinPlanner()
    assert builtin.solve(inst, bound=opt).answer() is None
    assert fd.solve(inst, bound=opt).answer() is None
    for result in (builtin.solve(inst, bound=opt + 1).answer(), fd.solve(inst, bound=opt + 1).answer()):
        assert result is not None and result.cost < opt + 1
        _check_plan(inst, result)


@pytest.mark.parametrize("case", MARKED, ids=_ids)
def test_heuristics_are_ordered_and_agree_on_the_optimum(case):
    inst = _instance(*case)
    search = inst.search
    opt = _optimum(*case)
    h_max = heuristics.make("hmax", search)(search.init)
    lm_cut = heuristics.make("lmcut", search)(search.init)
    assert h_max is not None and lm_cut is not None
    assert h_max <= lm_cut <= opt
    for name in HEURISTICS:
        result = astar(search, heuristic=name)
        assert result.cost == opt, name
        assert sum(search.cost[i] for i in result.plan) == opt


UNSOLVABLE = {
    # Relaxed-reachable but impossible: the planner has to exhaust the state space.
    "cycle": "(define (problem cycle) (:domain BLOCKS) (:objects a b c - block)"
    " (:init (clear a) (clear b) (clear c) (ontable a) (ontable b) (ontable c) (handempty))"
    " (:goal (and (on a b) (on b a))))",
    # Not even relaxed-reachable: (on a a) needs a block both held and clear.
    "self": "(define (problem self) (:domain BLOCKS) (:objects a b - block)"
    " (:init (clear a) (clear b) (ontable a) (ontable b) (handempty))"
    " (:goal (and (on a a))))",
}


@pytest.mark.parametrize("name", sorted(UNSOLVABLE))
def test_unsolvable_task_gives_none_from_both_planners(name, fd):
    domain = _domain("blocksworld")
    inst = Instance(domain, parse_problem_text(UNSOLVABLE[name], domain))
    for planner in (BuiltinPlanner(), fd):
        assert planner.solve(inst).answer() is None
        assert planner.solve(inst, bound=100).answer() is None
    for h in HEURISTICS:
        assert astar(inst.search, heuristic=h).plan is None


def _task(pre, add, cost, goal, init=0, delete=None, neg=None) -> SearchProblem:
    n = len(pre)
    return SearchProblem(
        max(m.bit_length() for m in (*pre, *add, goal, init)),
        init,
        goal,
        0,
        list(pre),
        list(neg or [0] * n),
        list(add),
        list(delete or [0] * n),
        list(cost),
    )


def test_lmcut_is_admissible_where_an_early_stop_of_h_max_would_overestimate():
    # p0..p4 each cost 1 and together reach g for 1 more (h_max 2, h+ 6); r costs 3 and
    # reaches g for 1 (h* = 4). An exploration that stops at the goal never sees r's
    # achiever of g, cuts {p_i} five times and returns 6.
    p = [1 << i for i in range(5)]
    r, g = 1 << 5, 1 << 6
    task = _task(pre=[0] * 5 + [0, sum(p), r], add=[*p, r, g, g], cost=[1] * 5 + [3, 1, 1], goal=g)
    assert heuristics.make("hmax", task)(0) == 2
    assert heuristics.make("lmcut", task)(0) == 4
    assert astar(task).cost == 4


def _state_space(p: SearchProblem) -> tuple[list[int], dict[int, int]]:
    """All reachable states and the exact goal distance of those that reach the goal."""
    acts = list(zip(p.pre, p.neg, p.add, p.delete, p.cost, strict=True))
    preds: dict[int, list[tuple[int, int]]] = {p.init: []}
    stack = [p.init]
    while stack:
        s = stack.pop()
        for pre, neg, add, dele, cost in acts:
            if s & pre == pre and not s & neg:
                t = (s & ~dele) | add
                if t not in preds:
                    preds[t] = []
                    stack.append(t)
                preds[t].append((s, cost))
    dist = {s: 0 for s in preds if s & p.goal == p.goal and not s & p.goal_neg}
    heap = [(0, s) for s in dist]
    while heap:
        d, s = heapq.heappop(heap)
        if d > dist[s]:
            continue
        for q, cost in preds[s]:
            if d + cost < dist.get(q, d + cost + 1):
                dist[q] = d + cost
                heapq.heappush(heap, (d + cost, q))
    return list(preds), dist


SMALL = [
    ("blocksworld", "p01.pddl"),
    ("childsnack", "p04.pddl"),
    ("ferry", "p06.pddl"),
    ("tpp", "p04.pddl"),
    ("visitall", "p04.pddl"),
    ("spanner", "p05.pddl"),
]


@pytest.mark.parametrize("case", SMALL, ids=_ids)
def test_heuristics_bound_the_exact_distance_on_every_reachable_state(case):
    search = _instance(*case).search
    states, dist = _state_space(search)
    rng = random.Random(1)
    order = list(range(len(search.pre)))
    rng.shuffle(order)  # LM-cut's tie-breaking depends on the action order
    for p in (search, search.restricted(order)):
        h_max, lm_cut = heuristics.make("hmax", p), heuristics.make("lmcut", p)
        for s in states:
            a, b, exact = h_max(s), lm_cut(s), dist.get(s)
            if exact is None:
                continue
            assert a is not None and b is not None
            assert a <= b <= exact
            for cap in range(1, b + 2):
                capped = lm_cut(s, cap)
                assert min(b, cap) <= capped <= exact
                assert min(a, cap) <= h_max(s, cap) <= a


def _uniform_cost(p: SearchProblem) -> int | None:
    """Cost of a cheapest plan by plain Dijkstra over states (no pruning, no heuristic)."""
    acts = list(zip(p.pre, p.neg, p.add, p.delete, p.cost, strict=True))
    best = {p.init: 0}
    heap = [(0, p.init)]
    while heap:
        g, s = heapq.heappop(heap)
        if g > best[s]:
            continue
        if s & p.goal == p.goal and not s & p.goal_neg:
            return g
        for pre, neg, add, dele, cost in acts:
            if s & pre == pre and not s & neg:
                t = (s & ~dele) | add
                if g + cost < best.get(t, g + cost + 1):
                    best[t] = g + cost
                    heapq.heappush(heap, (g + cost, t))
    return None


def _patched(p: SearchProblem, rng: random.Random) -> SearchProblem:
    """Like a model-search edit: new facts (some initially true) added to pre/add/delete masks."""
    n = p.n_facts + 3
    new = [1 << (p.n_facts + k) for k in range(3)]
    pre, add, dele = list(p.pre), list(p.add), list(p.delete)
    for masks in (pre, add, dele):
        for i in rng.sample(range(len(masks)), k=min(len(masks), 4)):
            masks[i] |= rng.choice(new)
    init = p.init | (new[0] if rng.random() < 0.5 else 0)
    return SearchProblem(n, init, p.goal, p.goal_neg, pre, list(p.neg), add, dele, list(p.cost))


@pytest.mark.parametrize("case", SMALL, ids=_ids)
def test_planner_matches_uniform_cost_search_on_patched_tasks(case):
    rng = random.Random(case[0])
    base = _instance(*case).search
    for _ in range(6):
        p = _patched(base, rng)
        truth = _uniform_cost(p)
        for h in HEURISTICS:
            result = astar(p, heuristic=h)
            assert result.cost == truth, h
            if truth is None:
                continue
            state = p.init
            for i in result.plan:
                assert state & p.pre[i] == p.pre[i] and not state & p.neg[i]
                state = (state & ~p.delete[i]) | p.add[i]
            assert state & p.goal == p.goal
            assert astar(p, bound=truth, heuristic=h).plan is None
            cheaper = astar(p, bound=truth + 1, heuristic=h)
            assert cheaper.plan is not None and cheaper.cost == truth


def test_relevance_pruning_keeps_an_optimal_plan_and_drops_useless_actions():
    search = _instance("rovers", "p01.pddl").search
    keep = relevant_actions(search)
    assert keep is not None and len(keep) < len(search.pre)
    assert astar(search.restricted(keep), heuristic="blind").cost == _optimum("rovers", "p01.pddl")
    unreachable = _task(pre=[1], add=[2], cost=[1], goal=2)  # fact 0 never holds
    assert relevant_actions(unreachable) is None


def test_packing_example_agrees_with_fast_downward(packing, fd):
    domain, problem = packing
    inst = Instance(domain, problem, task=ground(domain, problem))
    ours, theirs = BuiltinPlanner().solve(inst).answer(), fd.solve(inst).answer()
    assert ours is not None and theirs is not None and ours.cost == theirs.cost
    _check_plan(inst, ours)
    assert BuiltinPlanner().solve(inst, bound=ours.cost).answer() is None
