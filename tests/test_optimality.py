"""The optimality test C3 (learning/optimality.py) against independent exhaustive checks.

Random tiny domains (the generator of test_random_domains.py) and random models of
their model space: each model's verdict on each trace is recomputed from scratch, the
model written as PDDL, read back and grounded, C1 and C2 by execution and C3 by a
plain uniform-cost search over all states. The model tester must agree on every
(model, trace), whichever of C3's steps (a proven task, the split bound, a search)
answered. Then the pieces on their own: coverage by a proven task (monotonicity),
the split bound on Rovers without `calibrated`, the projection bound, and the
landmark bound that A* passes from a state to its successors.
"""

from __future__ import annotations

import heapq
import random
import time

import pytest

from concretize.learning.modelspace import CandidateModel, ModelSpace, canonical_model, canonical_predicate
from concretize.learning.modeltest import ModelPatch, ModelTester
from concretize.learning.optimality import ProvenTasks, counting_pattern
from concretize.planning.astar import relevant_actions
from concretize.planning.backends import BuiltinPlanner, Instance, make_planner
from concretize.planning.execution import reaches_goal, unjustified_step
from concretize.planning.grounding import ground
from concretize.planning.heuristics import LMCut, projection_cost
from concretize.planning.outcome import Budget, PlannerLimit, Status
from concretize.planning.search_problem import SearchProblem
from concretize.strips.model import Part
from concretize.strips.pddl_io import domain_to_pddl, parse_domain, parse_domain_text, parse_problem
from concretize.traces.teacher import teacher_traces

from conftest import ipc
from random_cases import cheapest_cost, first_case, random_models


def _independent_verdict(model: CandidateModel, trace) -> bool:
    """C1, C2 and C3 of `trace` in `model` (no unknown start facts), from the model's PDDL."""
    domain = parse_domain_text(domain_to_pddl(model.domain))
    task = ground(domain, trace.problem)
    plan = [task.action(op, args) for op, args in trace.plan.steps]
    if not reaches_goal(task, plan) or unjustified_step(task, plan) is not None:
        return False
    return cheapest_cost(task, task.init, trace.cost) is None






SEEDS = range(40)


# make test-fast runs the first 6 seeds.
@pytest.mark.parametrize("seed", [s if s < 6 else pytest.param(s, marks=pytest.mark.slow) for s in SEEDS])
def test_model_test_agrees_with_an_exhaustive_search_on_random_models(seed):
    case = first_case(seed)
    if case is None:
        pytest.skip("no draw in 100 where the removal makes M~ fail")
    incomplete, traces, settings = case
    space = ModelSpace(incomplete, settings["max_arity"])
    tester = ModelTester(space, traces)
    rng = random.Random(seed)
    for model in random_models(space, rng, 30, 3):
        edits = tester.patch_edits(model)
        for ctx in tester.contexts:
            ours = tester.test_trace(model, edits, ctx).passed
            assert ours == _independent_verdict(model, ctx.trace), (model.key, ctx.trace.name)


@pytest.mark.parametrize("seed", [s if s < 3 else pytest.param(s, marks=pytest.mark.slow) for s in range(20)])
def test_model_test_agrees_with_an_exhaustive_search_on_random_models_with_negative_preconditions(seed):
    """The same on domains declaring `:negative-preconditions`, whose random models have neg edits."""
    case = first_case(seed, negative=True)
    if case is None:
        pytest.skip("no draw in 100 where the removal makes M~ fail")
    incomplete, traces, settings = case
    space = ModelSpace(incomplete, settings["max_arity"])
    tester = ModelTester(space, traces)
    models = random_models(space, random.Random(seed), 30, 3)
    assert any(part == Part.NEG for m in models for _, es in m.key for _, part, _ in es)
    for model in models:
        edits = tester.patch_edits(model)
        for ctx in tester.contexts:
            ours = tester.test_trace(model, edits, ctx).passed
            assert ours == _independent_verdict(model, ctx.trace), (model.key, ctx.trace.name)


@pytest.mark.slow
def test_proven_tasks_and_searches_both_answer_questions_of_the_random_cases():
    """The agreement above is not vacuous: C3 questions are answered both ways, with proofs and plans."""
    proven = searches = refuted = 0
    for seed in SEEDS:
        case = first_case(seed)
        if case is None:
            continue
        incomplete, traces, settings = case
        space = ModelSpace(incomplete, settings["max_arity"])
        tester = ModelTester(space, traces)
        for model in random_models(space, random.Random(seed), 30, 3):
            edits = tester.patch_edits(model)
            for ctx in tester.contexts:
                tester.test_trace(model, edits, ctx)
        proven += tester.c3_stats.proven_tasks
        searches += tester.c3_stats.searches
        refuted += tester.c3_stats.refuted
    assert proven > 0
    assert searches > refuted > 0


@pytest.fixture(scope="module")
def rovers():
    """Rovers without `calibrated`, teacher traces of the corpus problems p01-p04."""
    complete = parse_domain(ipc("rovers"))
    problems = [(p, parse_problem(ipc("rovers", f"{p}.pddl"), complete)) for p in ("p01", "p02", "p03", "p04")]
    incomplete, traces = teacher_traces(complete, frozenset({"calibrated"}), problems, BuiltinPlanner())
    return complete, incomplete, traces


def _calibrated_models(space: ModelSpace) -> dict[str, CandidateModel]:
    """Two ways to require a calibration per image: a 0-ary token and the true (camera, rover) predicate."""
    ops = {op.name: i for i, op in enumerate(space.domain.operators)}
    cal, take = ops["calibrate"], ops["take_image"]
    token = canonical_predicate(0, [(cal, Part.ADD, ()), (take, Part.PRE, ()), (take, Part.DEL, ())])
    # calibrate(?r ?i ?t ?w), take_image(?r ?p ?o ?i ?m): the atom (?i ?r)
    true = canonical_predicate(2, [(cal, Part.ADD, (1, 0)), (take, Part.PRE, (3, 0)), (take, Part.DEL, (3, 0))])
    return {name: CandidateModel(space, canonical_model([k])) for name, k in (("token", token), ("true", true))}


@pytest.mark.slow
def test_split_bound_proves_the_calibrated_models_optimal_without_search(rovers):
    _, incomplete, traces = rovers
    space = ModelSpace(incomplete, 2)
    tester = ModelTester(space, traces)
    for name, model in _calibrated_models(space).items():
        edits = tester.patch_edits(model)
        verdicts = [tester.test_trace(model, edits, ctx).passed for ctx in tester.contexts]
        assert verdicts == [_independent_verdict(model, t) for t in traces], name
    assert all(_independent_verdict(_calibrated_models(space)["true"], t) for t in traces)
    stats = tester.c3_stats
    # Traces whose images need a calibration each are proved by the split bound alone.
    assert stats.split_bound >= 2
    assert stats.split_bound + stats.proven_tasks + stats.searches == tester.c3_calls


def test_counting_pattern_follows_the_new_atom_to_the_goals_that_need_it(rovers):
    _, incomplete, traces = rovers
    space = ModelSpace(incomplete, 2)
    tester = ModelTester(space, traces)
    model = _calibrated_models(space)["token"]
    ctx = tester.contexts[2]
    patch = ModelPatch(ctx, tester.patch_edits(model))
    p = patch.search_problem(0)
    r = p.restricted(relevant_actions(p))
    pattern = counting_pattern(r, ctx.new_bits, 14)
    names = {ctx.task.facts[i].predicate for i in range(len(ctx.task.facts)) if pattern >> i & 1}
    assert names == {"pred_1", "have_image", "communicated_image_data"}


def test_a_task_with_more_preconditions_fewer_adds_and_more_deletes_is_covered():
    # facts: 0 = goal, 1 = new atom; actions: a0 makes the goal and needs 1, a1 adds 1
    base = SearchProblem(2, 0, 1, 0, [0, 0], [0, 0], [1, 0], [0, 0], [1, 1])
    proven = ProvenTasks(base)
    stored = SearchProblem(2, 0, 1, 0, [2, 0], [0, 0], [1, 2], [0, 0], [1, 1])
    proven.add(stored.init, proven.delta(stored))
    tighter = [
        SearchProblem(2, 0, 1, 0, [2, 2], [0, 0], [1, 2], [0, 0], [1, 1]),  # another precondition
        SearchProblem(2, 0, 1, 0, [2, 0], [0, 0], [1, 0], [0, 0], [1, 1]),  # an add removed
        SearchProblem(2, 0, 1, 0, [2, 0], [0, 0], [1, 2], [2, 0], [1, 1]),  # a delete
    ]
    for p in tighter:
        assert proven.covers(p.init, proven.delta(p))
    looser = [
        SearchProblem(2, 2, 1, 0, [2, 0], [0, 0], [1, 2], [0, 0], [1, 1]),  # the atom true at the start
        SearchProblem(2, 0, 1, 0, [0, 0], [0, 0], [1, 2], [0, 0], [1, 1]),  # a precondition dropped
        SearchProblem(2, 0, 1, 0, [2, 0], [0, 0], [3, 2], [0, 0], [1, 1]),  # an add more
    ]
    for p in looser:
        assert not proven.covers(p.init, proven.delta(p))


def _state_space(p: SearchProblem) -> tuple[list[int], dict[int, int]]:
    """Reachable states and their exact goal distances (backward Dijkstra)."""
    acts = list(zip(p.pre, p.neg, p.add, p.delete, p.cost, strict=True))
    states, edges, stack = {p.init}, [], [p.init]
    while stack:
        s = stack.pop()
        for pre, neg, add, dele, cost in acts:
            if s & pre == pre and not s & neg:
                t = (s & ~dele) | add
                edges.append((s, t, cost))
                if t not in states:
                    states.add(t)
                    stack.append(t)
    into: dict[int, list[tuple[int, int]]] = {}
    for s, t, c in edges:
        into.setdefault(t, []).append((s, c))
    dist = {s: 0 for s in states if s & p.goal == p.goal and not s & p.goal_neg}
    heap = [(0, s) for s in dist]
    while heap:
        d, t = heapq.heappop(heap)
        if d > dist[t]:
            continue
        for s, c in into.get(t, ()):
            if d + c < dist.get(s, d + c + 1):
                dist[s] = d + c
                heapq.heappush(heap, (d + c, s))
    return sorted(states), dist


@pytest.mark.parametrize("problem", ["p01.pddl", "p02.pddl"])
def test_landmark_and_projection_bounds_never_exceed_the_exact_distance(problem):
    domain = parse_domain(ipc("rovers"))
    task = ground(domain, parse_problem(ipc("rovers", problem), domain))
    full = SearchProblem.from_task(task)
    p = full.restricted(relevant_actions(full))
    states, dist = _state_space(p)
    lmcut = LMCut(p)
    acts = list(zip(p.pre, p.neg, p.add, p.delete, strict=True))
    rng = random.Random(3)
    patterns = [sum(1 << f for f in rng.sample(range(p.n_facts), 6)) for _ in range(4)]
    checked = 0
    for s in states[:: max(1, len(states) // 300)]:
        if s not in dist:
            continue
        value, total, charge = lmcut.with_landmarks(s)
        assert total <= value <= dist[s]
        for i, (pre, neg, add, dele) in enumerate(acts):
            if s & pre == pre and not s & neg:
                t = (s & ~dele) | add
                if t in dist:
                    assert total - charge.get(i, 0) <= dist[t]
                    checked += 1
        here = SearchProblem(p.n_facts, s, p.goal, p.goal_neg, p.pre, p.neg, p.add, p.delete, p.cost)
        for pattern in patterns:
            assert projection_cost(here, pattern, p.cost) <= dist[s]
    assert checked > 100


def test_the_c3_breakdown_is_written_to_the_manifest_and_read_back(rovers, tmp_path):
    from concretize.api import learn
    from concretize.learning.candidates import read_candidates

    _, incomplete, traces = rovers
    result = learn(incomplete, traces[:2], max_changes=3, out=tmp_path / "out")
    c3 = result.stats.c3
    assert c3.split_bound + c3.proven_tasks + c3.searches == result.stats.c3_calls > 0
    assert read_candidates(tmp_path / "out").stats.c3.to_json() == c3.to_json()  # seconds rounded as written


@pytest.mark.slow
def test_fast_downward_as_c3_planner_gives_the_same_verdicts_and_bounds_m_tilde_itself(rovers):
    from concretize.planning.backends import FastDownwardPlanner

    _, incomplete, traces = rovers
    space = ModelSpace(incomplete, 2)
    planner = FastDownwardPlanner()
    try:
        ours = ModelTester(space, traces, planner=planner)
        builtin = ModelTester(space, traces)
        for name, model in _calibrated_models(space).items():
            edits = ours.patch_edits(model)
            for a, b in zip(ours.contexts, builtin.contexts, strict=True):
                assert ours.test_trace(model, edits, a).passed == builtin.test_trace(model, edits, b).passed, name
        assert ours.c3_stats.split_bound == builtin.c3_stats.split_bound >= 2
        assert ours.c3_stats.m_tilde_searches == builtin.c3_stats.m_tilde_searches > 0
        assert planner.calls >= ours.c3_stats.m_tilde_searches
    finally:
        planner.close()


def _rovers_p03() -> SearchProblem:
    """Rovers p03 in M*, whose optimum is 11."""
    domain = parse_domain(ipc("rovers"))
    return SearchProblem.from_task(ground(domain, parse_problem(ipc("rovers", "p03.pddl"), domain)))


def _raise_on_second_call(calls: list):
    """A budget check that counts its calls in `calls` and raises TimeoutError on the second."""

    def check():
        calls.append(1)
        if len(calls) == 2:
            raise TimeoutError

    return check


def test_a_long_search_calls_its_budget_check_and_stops_when_it_raises():
    from concretize.planning.astar import CHECK_INTERVAL, astar

    p = _rovers_p03()
    calls = []
    check = _raise_on_second_call(calls)

    with pytest.raises(TimeoutError):
        astar(p, bound=11, heuristic="blind", check=check)  # the optimum: a proof over every cheaper state
    assert len(calls) == 2
    assert astar(p, bound=11, heuristic="blind").expanded > 2 * CHECK_INTERVAL


def test_a_budget_stop_inside_a_c3_call_records_where_it_stopped():
    from concretize.learning.optimality import OptimalityTest
    from concretize.learning.stats import C3Stats
    from concretize.planning.astar import CHECK_INTERVAL, astar

    p = _rovers_p03()
    calls = []
    check = _raise_on_second_call(calls)

    stats = C3Stats()
    test = OptimalityTest(p, 11, stats, check)
    test.split.active = False  # straight to the search: a blind proof over every state cheaper than 11
    with pytest.raises(TimeoutError):
        test.cheaper_plan(p, 0, lambda q: astar(q, bound=11, heuristic="blind", check=test.progress).plan)
    assert stats.stopped_call == 1
    assert stats.stopped_in == "the search in the model for a plan cheaper than 11"
    assert stats.stopped_expanded == 2 * CHECK_INTERVAL
    assert stats.stopped_seconds > 0 and stats.searches == 0


@pytest.mark.parametrize("name", ["fd", "symk"])
def test_a_compiled_engine_stops_at_its_time_and_memory_limits_and_a_stop_is_no_proof(name):
    domain = parse_domain(ipc("rovers"))
    inst = Instance(domain, parse_problem(ipc("rovers", "p03.pddl"), domain))
    planner = make_planner(name)
    try:
        assert planner.solve(inst, budget=Budget.within(60, 2000)).answer().cost == 11
        assert planner.solve(inst, bound=11, budget=Budget.within(60, 2000)).status is Status.NONE
        stopped = planner.solve(inst, bound=11, budget=Budget.within(0.001))
        assert stopped.status is Status.TIME and stopped.found is None
        with pytest.raises(PlannerLimit, match="time limit"):
            stopped.answer()
        starved = planner.solve(inst, bound=11, budget=Budget(memory_mib=8))
        assert starved.status is Status.MEMORY
        with pytest.raises(PlannerLimit, match="memory limit of 8 MiB"):
            starved.answer()
    finally:
        planner.close()


def test_the_builtin_planner_stops_at_its_budget_and_a_stop_is_no_proof():
    domain = parse_domain(ipc("rovers"))
    inst = Instance(domain, parse_problem(ipc("rovers", "p03.pddl"), domain))
    planner = BuiltinPlanner("blind", "blind")  # a proof over every state cheaper than 11: many budget checks
    stopped = planner.solve(inst, bound=11, budget=Budget(time.perf_counter() - 1))
    assert stopped.status is Status.TIME and stopped.found is None
    with pytest.raises(PlannerLimit):
        stopped.answer()
    assert planner.solve(inst, bound=11, budget=Budget(memory_mib=1)).status is Status.MEMORY
    assert planner.solve(inst, bound=11).status is Status.NONE


def test_a_budget_reached_inside_fast_downward_stops_learning_with_a_partial_result(rovers):
    from concretize.learning.methods.context import SearchContext
    from concretize.learning.settings import LearnSettings
    from concretize.learning.stats import LearnStats

    _, incomplete, traces = rovers
    stats = LearnStats()
    search = SearchContext(incomplete, traces, LearnSettings(planner="fd", max_changes=3), stats)
    search.tester.budget = Budget(memory_mib=8)  # below what Fast Downward needs; this process is not limited
    search.run()
    assert not stats.complete
    assert stats.stop_reason == "memory limit of 8 MiB reached in Fast Downward"
    c3 = search.tester.c3_stats
    assert c3.stopped_call >= 1 and "search" in c3.stopped_in
    assert c3.stopped_expanded is None  # Fast Downward's expansions are not counted as it runs
