"""The robust planner: the exact optimum over the worlds, checked against enumeration; worlds; bad inputs."""

from __future__ import annotations

import heapq
import random
from fractions import Fraction

import pytest

from concretize.data import data_path
from concretize.errors import InputError
from concretize.planning.execution import step_ge
from concretize.planning.plan_evaluation import evaluate_plan
from concretize.robust.planner import evaluate_steps, plan_over_worlds
from concretize.robust.worlds import build_worlds
from concretize.strips.pddl_io import parse_domain_text, parse_problem, parse_problem_text
from concretize.traces.projection import project_problem

from robust_cases import (
    REMOVED,
    TOY,
    TOY_PROBLEM,
    TRIP,
    TRIP_3,
    TRIP_PROBLEM,
    candidate_set,
    grounded_worlds,
    learned_packing,
    model,
    random_model,
)


def brute_force(ws, max_len: int | None = None) -> tuple[Fraction, int]:
    """The best (probability, cost) over every plan (of at most `max_len` steps, for unit costs).

    Independent of the robust planner: each world is grounded on its own from the
    candidate's PDDL model and the completed start state, and plans are enumerated
    cheapest first, those that lead to the same joint state once (the cheapest).
    Without `max_len` every reachable joint state is visited.
    """
    tasks, labels, acts = grounded_worlds(ws)
    costs = [a.cost for a in ws.task.actions]
    assert max_len is None or set(costs) <= {1}

    def value(joint) -> Fraction:
        return sum(
            (w.probability for w, t, s in zip(ws.worlds, tasks, joint, strict=True) if t.is_goal(s)), Fraction(0)
        )

    start = tuple(t.init for t in tasks)
    best = (value(start), 0)
    done: set = set()
    queue = [(0, 0, start)]
    while queue:
        cost, depth, joint = heapq.heappop(queue)
        if joint in done:
            continue
        done.add(joint)
        v = value(joint)
        if v > best[0]:
            best = (v, cost)
        if max_len is not None and depth == max_len:
            continue
        for k in range(len(labels)):
            new = tuple(step_ge(s, acts[i][k]) for i, s in enumerate(joint))
            if new not in done:
                heapq.heappush(queue, (cost + costs[k], depth + 1, new))
    return best


@pytest.fixture(scope="module")
def trip():
    incomplete = parse_domain_text(TRIP)
    problem = parse_problem_text(TRIP_PROBLEM, incomplete)
    models = {
        "charge first": model(incomplete, [("charge", "add", ()), ("move", "pre", ())]),
        "as is": incomplete,
        "wait after charging": model(incomplete, [("wait", "add", ()), ("charge", "del", ()), ("move", "pre", ())]),
        "charge after waiting": model(incomplete, [("charge", "add", ()), ("wait", "del", ()), ("move", "pre", ())]),
        "never": model(incomplete, [("move", "pre", ())]),
    }
    return incomplete, problem, models


@pytest.mark.parametrize(
    ("names", "weights", "probability", "cost"),
    [
        # charge, wait, move: every world reaches the goal
        (["charge first", "as is", "wait after charging"], [0.5, 0.3, 0.2], Fraction(1), 3),
        # a world where moving is impossible caps the probability
        (["charge first", "as is", "wait after charging", "never"], [0.4, 0.2, 0.2, 0.2], Fraction(4, 5), 3),
        # charge, move (0.75, cost 2) loses to wait, move, charge, move (1, cost 4): a second move
        # is a no-op where the first one worked
        (["as is", "wait after charging", "charge after waiting"], [0.25, 0.25, 0.5], Fraction(1), 4),
        # 2 models: the cheapest plan that serves both
        (["charge first", "charge after waiting"], [0.5, 0.5], Fraction(1), 2),
    ],
)
def test_hand_made_worlds_have_the_known_optimum(trip, names, weights, probability, cost):
    incomplete, problem, models = trip
    ws = build_worlds(candidate_set(incomplete, [(models[n], w) for n, w in zip(names, weights, strict=True)]), problem)
    result = plan_over_worlds(ws)
    assert result.complete and result.upper_bound == result.probability
    assert (Fraction(result.probability).limit_denominator(1000), result.cost) == (probability, cost)
    assert brute_force(ws, 6) == (probability, cost)
    assert result.cost == len(result.plan)


def test_hedging_plan_of_the_third_case(trip):
    incomplete, problem, models = trip
    cs = candidate_set(incomplete, [(models["wait after charging"], 0.5), (models["charge after waiting"], 0.5)])
    result = plan_over_worlds(build_worlds(cs, problem))
    # each world needs the other's order: the plan moves twice, and the first move is skipped in one world
    assert result.probability == 1.0 and result.cost == 4
    assert sum(op == "move" for op, _ in result.plan.steps) == 2
    assert all(len(run.skipped) == 1 for run in result.runs)




TRIP_COSTS = (
    TRIP.replace(":typing)", ":typing :action-costs)")
    .replace("(charged) (rested))", "(charged) (rested))\n  (:functions (total-cost) - number)")
    .replace("(and (charged))", "(and (charged) (increase (total-cost) 2))")
    .replace("(and (rested))", "(and (rested) (increase (total-cost) 1))")
    .replace("(not (at ?a)))", "(not (at ?a)) (increase (total-cost) 3))")
    .replace(
        "(:action move",
        """(:action fly :parameters (?a - place ?b - place)
    :precondition (and (at ?a)) :effect (and (at ?b) (not (at ?a)) (increase (total-cost) 10)))
  (:action move""",
    )
)


@pytest.mark.parametrize("completions", ["learned", "powerset"])
@pytest.mark.parametrize(("domain", "problem"), [(TOY, TOY_PROBLEM), (TRIP, TRIP_3)], ids=["toy", "trip"])
def test_random_instances_match_enumeration_of_all_plans(domain, problem, completions):
    incomplete = parse_domain_text(domain)
    problem = parse_problem_text(problem, incomplete)
    rng = random.Random(7)
    max_len, equal = 7, 0
    for _ in range(30):
        models = [(random_model(rng, incomplete), rng.choice([1, 2, 3])) for _ in range(rng.randint(2, 4))]
        total = sum(w for _, w in models)
        cs = candidate_set(incomplete, [(d, w / total) for d, w in models], init_facts=rng.randint(0, 1))
        ws = build_worlds(cs, problem, completions)
        try:
            result = plan_over_worlds(ws, heuristic=rng.choice(["hmax", "lmcut"]))
        except InputError:  # no world can reach the goal
            assert brute_force(ws, max_len)[0] == 0
            continue
        probability, _ = evaluate_steps(ws, list(result.plan.steps))
        assert float(probability) == result.probability
        best_p, best_c = brute_force(ws, max_len)
        # no plan up to max_len beats ours, and when ours is that short, none matches it more cheaply
        assert not (best_p > probability or (best_p == probability and best_c < result.cost))
        if len(result.plan) <= max_len:
            assert (best_p, best_c) == (probability, result.cost)
            equal += 1
    assert equal >= 20


@pytest.mark.slow
@pytest.mark.parametrize("completions", ["learned", "powerset"])
def test_random_instances_with_action_costs_match_all_plans(completions):
    incomplete = parse_domain_text(TRIP_COSTS)
    problem = parse_problem_text(
        TRIP_3.replace("(road s g)", "(road s g) (= (total-cost) 0)").replace(
            "(:goal (and (at g))))", "(:goal (and (at g))) (:metric minimize (total-cost)))"
        ),
        incomplete,
    )
    rng = random.Random(11)
    checked = 0
    for _ in range(200):
        if checked == 20:
            break
        models = [(random_model(rng, incomplete), rng.choice([1, 2, 3])) for _ in range(rng.randint(2, 4))]
        total = sum(w for _, w in models)
        cs = candidate_set(incomplete, [(d, w / total) for d, w in models], init_facts=rng.randint(0, 1))
        ws = build_worlds(cs, problem, completions)
        if len(ws.worlds) > 8:  # the enumeration below visits every reachable joint state
            continue
        checked += 1
        try:
            result = plan_over_worlds(ws, heuristic=rng.choice(["hmax", "lmcut"]))
        except InputError:
            assert brute_force(ws)[0] == 0
            continue
        probability, _ = evaluate_steps(ws, list(result.plan.steps))
        assert brute_force(ws) == (probability, result.cost)
        assert result.cost == sum(ws.task.action(op, args).cost for op, args in result.plan.steps)
    assert checked == 20


def test_learned_completions_are_the_subsets_up_to_the_bound():
    incomplete = parse_domain_text(TOY)
    problem = parse_problem_text(TOY_PROBLEM, incomplete)
    required = model(incomplete, [("work", "pre", ("?o",))], ("obj",))
    only_added = model(incomplete, [("prep", "add", ()), ("wipe", "add", ("?o",))], ("obj",), "pred_2")
    cs = candidate_set(incomplete, [(required, 0.75), (only_added, 0.25)], init_facts=1)
    ws = build_worlds(cs, problem)
    mus = sorted((ws.models[w.model].name, tuple(map(str, ws.mu_atoms(w)))) for w in ws.worlds)
    # (pred_1 a), (pred_1 b) are required by (work a), (work b); nothing requires pred_2
    assert mus == [("m1", ()), ("m1", ("(pred_1 a)",)), ("m1", ("(pred_1 b)",)), ("m2", ())]
    assert [w.probability for w in ws.worlds] == [Fraction(1, 4)] * 3 + [Fraction(1, 4)]
    assert len(build_worlds(cs, problem, "powerset").worlds) == 4 + 1
    assert sum(w.probability for w in build_worlds(cs, problem, "powerset").worlds) == 1




@pytest.fixture
def packing_candidates():
    return learned_packing()


PACKING_3_BOXES = """
(define (problem roomy) (:domain packing)
  (:objects vase glass book - item box1 box2 box3 - box)
  (:init (handempty) (on_shelf vase) (on_shelf glass) (on_shelf book)
         (box_empty box1) (box_empty box2) (box_empty box3) (not_fragile book))
  (:goal (and (item_packed vase) (item_packed glass) (item_packed book))))
"""


@pytest.mark.slow
@pytest.mark.parametrize("completions", ["learned", "powerset"])
def test_packing_with_room_never_stacks(packing_candidates, completions):
    complete, cs = packing_candidates
    problem = parse_problem_text(PACKING_3_BOXES, complete)
    ws = build_worlds(cs, project_problem(problem, REMOVED), completions)
    result = plan_over_worlds(ws)
    # every item may be fragile in some world: with a box per item nothing needs a stack
    assert result.probability == 1.0 and result.cost == 9
    assert not any(op == "stack" for op, _ in result.plan.steps)
    assert evaluate_plan(complete, problem, result.plan).success_strict


@pytest.mark.slow
@pytest.mark.parametrize("completions", ["learned", "powerset"])
def test_packing_stacks_only_where_it_pays(packing_candidates, completions):
    complete, cs = packing_candidates
    problem = parse_problem(data_path("packing", "demo.pddl"), complete)
    ws = build_worlds(cs, project_problem(problem, REMOVED), completions)
    result = plan_over_worlds(ws)
    steps = list(result.plan.steps)
    task = ws.task
    risky = []  # stack steps that some world with positive probability forbids at the start
    for k, (op, args) in enumerate(steps):
        if op == "stack":
            i = task.action_index[(op, args)]
            extra = [ws.models[w.model].pre[i] & ~task.actions[i].pre for w in ws.worlds]
            if any(x & w.init != x for x, w in zip(extra, ws.worlds, strict=True) if w.probability > 0):
                risky.append(k)
    # two boxes for three items: a stack is unavoidable, and each risky one is needed:
    # dropping it lowers the success probability
    assert risky
    for k in risky:
        without, _ = evaluate_steps(ws, steps[:k] + steps[k + 1 :])
        assert without < Fraction(result.probability)
    assert evaluate_plan(complete, problem, result.plan).success_ge


def test_sampled_worlds_estimate_the_exact_probability(packing_candidates):
    complete, cs = packing_candidates
    problem = project_problem(parse_problem(data_path("packing", "demo.pddl"), complete), REMOVED)
    exact = build_worlds(cs, problem, "powerset")
    sampled = build_worlds(cs, problem, "powerset", max_worlds=100, samples=400, seed=3)
    assert exact.exact and not sampled.exact and sampled.population == exact.population
    assert sum(w.probability for w in sampled.worlds) == 1
    result = plan_over_worlds(sampled)
    truth, _ = evaluate_steps(exact, list(result.plan.steps))
    e = result.estimate
    assert e is not None and e.samples == 400
    assert e.low <= float(truth) <= e.high
    assert e.low < e.probability < e.high


def test_budget_gives_a_partial_result_with_a_sound_bound(packing_candidates):
    complete, cs = packing_candidates
    problem = project_problem(parse_problem(data_path("packing", "demo.pddl"), complete), REMOVED)
    ws = build_worlds(cs, problem)
    optimum = plan_over_worlds(ws)
    for budget in (1, 20, 100):
        partial = plan_over_worlds(ws, max_expansions=budget)
        assert not partial.complete and "expansion limit" in partial.stop_reason
        assert partial.probability <= optimum.probability <= partial.upper_bound


def test_bad_inputs_are_clear_errors(trip, packing_candidates):
    incomplete, problem, models = trip
    with pytest.raises(InputError, match="candidate set is empty"):
        build_worlds(candidate_set(incomplete, []), problem)
    with pytest.raises(InputError, match="unsolvable"):
        plan_over_worlds(build_worlds(candidate_set(incomplete, [(models["never"], 1.0)]), problem))
    stranded = parse_problem_text(TRIP_PROBLEM.replace("(road s g)", ""), incomplete)
    with pytest.raises(InputError, match="unsolvable"):
        plan_over_worlds(build_worlds(candidate_set(incomplete, [(incomplete, 1.0)]), stranded))
    other = parse_domain_text(TRIP.replace("(not (at ?a))", ""))
    with pytest.raises(InputError, match="not the incomplete model's action plus atoms of new predicates"):
        build_worlds(candidate_set(incomplete, [(other, 1.0)]), problem)


def test_a_stopped_search_falls_back_on_the_best_of_the_candidates_own_plans():
    """IPC Rovers without `calibrated`, learned from p01 and p02: on p03 the robust search over 56 worlds (28
    candidates and their safe completions) had reached the goal in no world after 40 s and wrote the empty plan
    at P 0. The candidates' own optimal plans, valued over the worlds, include one at P 23/56 that succeeds in
    M*: a stopped search falls back on the best of them (the default plan, optimal in M~, fails in every world)."""
    from concretize.api import learn, make_traces, robust_plan
    from concretize.learning.settings import LearnSettings
    from concretize.planning.backends import BuiltinPlanner, Instance
    from concretize.robust.planner import valued

    rovers = data_path("ipc", "rovers")
    made = make_traces(rovers / "domain.pddl", "calibrated", [rovers / "p01.pddl", rovers / "p02.pddl"])
    cs = learn(made.incomplete, made.traces, LearnSettings(method="ss"))
    assert len(cs.candidates) == 28
    complete = parse_domain_text((rovers / "domain.pddl").read_text())
    problem = project_problem(parse_problem(rovers / "p03.pddl", complete), made.removed)
    result = robust_plan(cs, problem, max_expansions=64, planner="builtin")
    assert not result.complete and result.fallback == "candidates"
    assert result.default is not None and result.default.probability == 0
    planner = BuiltinPlanner()
    own = [planner.solve(Instance(d, problem)).answer() for c in cs.candidates for d in (c.domain, c.safe) if d]
    values = [valued(result.worlds, p.plan, p.cost) for p in own if p is not None]
    best = max(v.probability for v in values)
    assert result.probability == best == 23 / 56 and result.cost == min(v.cost for v in values if v.probability == best)
    judged = evaluate_plan(complete, parse_problem(rovers / "p03.pddl", complete), result.plan, planner)
    assert judged.success_strict
