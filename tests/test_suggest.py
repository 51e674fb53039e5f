"""`concretize suggest`: exact scores on hand-made cases, ties, and a brute-force recomputation."""

from __future__ import annotations

import json
import random
from fractions import Fraction
from itertools import combinations
from types import SimpleNamespace

import pytest

from concretize.api import learn, suggest
from concretize.cli import main
from concretize.evaluation.configs import configuration, instances, true_model_key
from concretize.evaluation.teaching import generated_pool
from concretize.learning.candidates import write_candidates
from concretize.learning.modelspace import ModelSpace
from concretize.learning.settings import LearnSettings
from concretize.planning.backends import BuiltinPlanner, Instance
from concretize.planning.execution import applicable, execute, successor, unjustified_step
from concretize.planning.grounding import ground
from concretize.strips.pddl_io import parse_domain, parse_problem, parse_problem_text
from concretize.strips.plans import Plan
from concretize.traces.projection import project_problem
from concretize.traces.teacher import demonstrated_traces, teacher_traces

from helpers import DOMAINS, traces_for

# Coffee (tests/domains/coffee.pddl) without `clean`: after coffee-1 (wash c1, pour c1) the
# candidates are "a washed cup may be poured" (per cup, M*'s own) and "after any wash, any cup
# may be poured" (0-ary), weight 1/2 each.


def coffee(init_facts: int = 0):
    incomplete, traces = traces_for("coffee.pddl", {"clean"}, ["coffee-1.pddl"])
    return incomplete, traces, learn(incomplete, traces, LearnSettings(method="bf", init_facts=init_facts))


def problems(incomplete):
    """coffee-1 (one cup, as the trace), coffee-2 (fill two cups), coffee-3 (fill c1 of two), coffee-4
    (fill c1 and c3 of three), projected."""
    complete = parse_domain(DOMAINS / "coffee.pddl")
    out = []
    for k in (1, 2, 3, 4):
        out.append(project_problem(parse_problem(DOMAINS / f"coffee-{k}.pddl", complete), frozenset({"clean"})))
    return out


def by_name(suggestions):
    return {r.name: r for r in suggestions.ranked}


# --- exact expectations ---------------------------------------------------------


def test_a_splitting_problem_ranks_before_a_useless_one():
    incomplete, _traces, cs = coffee()
    s = suggest(cs, problems(incomplete)[:2])
    assert [r.name for r in s.ranked] == ["coffee-2", "coffee-1"]
    split, useless = s.ranked
    # coffee-2, fill both cups: the per-cup teacher washes both (cost 4), which the 0-ary model
    # refutes (one wash is enough there: C2); the 0-ary teacher washes once (cost 3), and the per-cup
    # model cannot pour the unwashed cup (C1). Each teacher keeps only itself.
    assert (split.score, split.best, split.expected_survivors, split.worst_case) == (Fraction(1, 2),) * 2 + (1, 1)
    assert split.verdict == "splits" and split.teacher_cost == Fraction(7, 2)
    assert sorted((b.survivors, b.probability) for b in split.branches) == [
        (("candidate_01.pddl",), Fraction(1, 2)),
        (("candidate_02.pddl",), Fraction(1, 2)),
    ]
    # coffee-1 is the trace itself: both teachers wash c1 and pour it, both candidates keep.
    assert (useless.score, useless.best, useless.expected_survivors, useless.worst_case) == (1, 1, 2, 2)
    assert useless.verdict == "useless"
    assert useless.why() == "useless: every candidate behaves the same on it"


def test_ties_between_optimal_plans_count_against_us():
    # coffee-3, fill c1 of two cups. The per-cup teacher must wash c1: both candidates keep. The
    # 0-ary teacher has two optimal plans: "wash c1, pour c1" (both keep) and "wash c2, pour c1"
    # (the per-cup model cannot pour c1): the score assumes the first, `best` the second.
    incomplete, traces, cs = coffee()
    [r] = suggest(cs, problems(incomplete)[2:3]).ranked
    assert r.score == 1 and r.best == Fraction(3, 4) and r.tie_sensitive == Fraction(1, 2)
    assert r.verdict == "splits on ties"
    zero_ary = next(t for t in r.teachers if len(t.best) == 1)
    assert zero_ary.worst == ("candidate_01.pddl", "candidate_02.pddl") and zero_ary.best == ("candidate_01.pddl",)
    # Learning from each of the two plans, shown by the 0-ary teacher, gives exactly those sets.
    files = {c.file: c for c in cs.candidates}
    teacher = files[zero_ary.model].domain
    complete_problem = r.problem.with_init(r.problem.init)
    keys = {c.file: c.model.key for c in cs.candidates}
    for steps, expected in (
        ((("wash", ("c1",)), ("pour", ("c1",))), zero_ary.worst),
        ((("wash", ("c2",)), ("pour", ("c1",))), zero_ary.best),
    ):
        _, extra = demonstrated_traces(
            teacher, frozenset({"pred_1"}), [("shown", complete_problem, Plan(steps))], BuiltinPlanner()
        )
        again = learn(incomplete, traces + extra, LearnSettings(method="bf"))
        assert {c.model.key for c in again.candidates} == {keys[f] for f in expected}


def test_the_top_suggestion_solved_in_m_star_shrinks_the_set_as_predicted():
    incomplete, traces, cs = coffee()
    top = suggest(cs, problems(incomplete)).top
    assert top.name == "coffee-2"
    truth = true_model_key(parse_domain(DOMAINS / "coffee.pddl"), {"clean"}, ModelSpace(incomplete))
    [truth_file] = [c.file for c in cs.candidates if c.model.key == truth]
    [predicted] = [t for t in top.teachers if t.model == truth_file]
    assert predicted.worst == predicted.best == (truth_file,)
    _, extra = traces_for("coffee.pddl", {"clean"}, ["coffee-2.pddl"])
    again = learn(incomplete, traces + extra, LearnSettings(method="bf"))
    assert [c.model.key for c in again.candidates] == [truth]


def test_a_single_candidate_leaves_nothing_to_split():
    incomplete, traces = traces_for("coffee.pddl", {"clean"}, ["coffee-1.pddl", "coffee-2.pddl"])
    cs = learn(incomplete, traces, LearnSettings(method="bf"))
    assert len(cs.candidates) == 1
    s = suggest(cs, problems(incomplete))
    assert {r.verdict for r in s.ranked} == {"useless"}
    assert s.ranked[0].why() == "useless: a single candidate, nothing to tell apart"


def test_a_problem_no_world_can_solve_is_useless():
    # packing without not_fragile, learned with one unknown start fact: every world lets one item
    # be stacked on, so a problem with three items and one box has no plan in any world.
    from concretize.data import data_path

    from helpers import packing_traces

    incomplete, traces = packing_traces({"not_fragile"})
    cs = learn(incomplete, traces, LearnSettings(method="ss", init_facts=1))
    text = """(define (problem crowded) (:domain packing) (:objects a b c - item x - box)
      (:init (handempty) (on_shelf a) (on_shelf b) (on_shelf c) (box_empty x))
      (:goal (and (item_packed a) (item_packed b) (item_packed c))))"""
    complete = parse_domain(data_path("packing", "domain.pddl"))
    problem = project_problem(parse_problem_text(text, complete), frozenset({"not_fragile"}))
    [r] = suggest(cs, [problem]).ranked
    assert r.unsolvable == 1 and r.teacher_cost is None
    assert r.why() == "useless: no candidate world can solve it"


# --- brute force ------------------------------------------------------------------


def brute_force(cs, problem):
    """(score, best, expected survivors): every teacher world, every optimal plan, the model test by hand."""
    base = ground(cs.incomplete, problem)  # M~'s ground actions: completions range over what they require
    total = sum(c.support for c in cs.candidates)
    weight = {c.file: Fraction(c.support, total) for c in cs.candidates}
    bound = cs.init_facts_bound
    planner = BuiltinPlanner()

    def completions(c):
        new = {p.name for p in c.new_predicates}
        atoms = set()
        for a in base.actions:
            op = c.domain.operator(a.operator)
            binding = dict(zip(op.parameter_names, a.args, strict=True))
            atoms |= {x.substitute(binding) for x in op.pre if x.predicate in new}
        atoms = sorted(atoms)
        return [frozenset(m) for k in range(min(bound, len(atoms)) + 1) for m in combinations(atoms, k)]

    def optimal_plans(domain, prob):
        best = planner.solve(Instance(domain, prob)).answer()
        if best is None:
            return None, []
        task = ground(domain, prob)
        plans = []

        def dfs(state, g, path):
            if task.is_goal(state):
                if g == best.cost:
                    plans.append(tuple(path))
                return
            for a in task.actions:
                if g + a.cost <= best.cost and applicable(state, a):
                    path.append((a.operator, a.args))
                    dfs(successor(state, a), g + a.cost, path)
                    path.pop()

        dfs(task.init, 0, [])
        return best.cost, plans

    def passes(c, plan, cost):
        for mu in completions(c):
            prob = problem.with_init(problem.init | mu)
            task = ground(c.domain, prob)
            steps = [task.action(op, args) for op, args in plan]
            if not execute(task, steps).strictly_valid:  # C1 (a skipped step fails the trace)
                continue
            if unjustified_step(task, steps) is not None:  # C2
                continue
            if planner.solve(Instance(c.domain, prob), bound=cost).answer() is None:  # C3
                return True
        return False

    score = best_score = expected = Fraction(0)
    for teacher in cs.candidates:
        mus = completions(teacher)
        for mu in mus:
            p = weight[teacher.file] / len(mus)
            cost, plans = optimal_plans(teacher.domain, problem.with_init(problem.init | mu))
            if cost is None:
                left = [frozenset(weight)]
            else:
                left = [frozenset(c.file for c in cs.candidates if passes(c, plan, cost)) for plan in plans]
            ranked = sorted(left, key=lambda s: (sum(weight[f] for f in s), len(s)))
            score += p * sum(weight[f] for f in ranked[-1])
            best_score += p * sum(weight[f] for f in ranked[0])
            expected += p * len(ranked[-1])
    return score, best_score, expected


@pytest.mark.parametrize("init_facts", [0, 1])
def test_scores_equal_a_brute_force_over_all_teachers_and_plans(init_facts):
    incomplete, _traces, cs = coffee(init_facts)
    assert len(cs.candidates) == 2
    s = by_name(suggest(cs, problems(incomplete)))
    for p in problems(incomplete):
        r = s[p.name]
        assert (r.score, r.best, r.expected_survivors) == brute_force(cs, p), p.name
    if init_facts:  # the start facts make coffee-4 split even in the worst case
        assert s["coffee-4"].verdict == "splits" and s["coffee-4"].worlds > 2


@pytest.mark.slow
def test_scores_equal_a_brute_force_on_robot_packing():
    # Robot packing after two demonstrations, with two unknown start facts: 4 candidates, 25 teacher
    # worlds on the scenario, action costs 1 and 2, and ties that matter (best < score).
    from concretize.data import data_path, demonstrations

    complete = parse_domain(data_path("robot_packing", "domain.pddl"))
    removed = frozenset({"not_fragile"})
    demos = demonstrations("robot_packing", ("train1", "train2"), complete)
    incomplete, traces = demonstrated_traces(complete, removed, demos, BuiltinPlanner())
    cs = learn(incomplete, traces, LearnSettings(method="ss", init_facts=2, max_arity=1))
    assert len(cs.candidates) == 4
    scenario = project_problem(parse_problem(data_path("robot_packing", "scenario.pddl"), complete), removed)
    [r] = suggest(cs, [scenario]).ranked
    assert r.worlds == 25 and r.verdict == "splits" and r.best < r.score < 1
    assert (r.score, r.best, r.expected_survivors) == brute_force(cs, scenario)


# --- a benchmark domain -------------------------------------------------------------


@pytest.fixture(scope="module")
def rovers_soil():
    """Rovers without have_soil_analysis after the configuration's first trace (7 candidates), a pool of 6."""
    config = configuration("rovers-soil")
    planner = BuiltinPlanner()
    removed = frozenset(config.removed)
    incomplete, traces = teacher_traces(config.complete, removed, instances(config, planner).traces[:1], planner)
    result = learn(incomplete, traces, config.settings("ss"))
    pool = generated_pool("rovers", incomplete, 6, "test-pool")
    return config, incomplete, traces, result, pool


@pytest.mark.slow
def test_on_rovers_the_top_suggestion_splits_and_m_star_leaves_what_was_predicted(rovers_soil):
    config, incomplete, traces, cs, pool = rovers_soil
    s = suggest(cs, [projected for _, _, projected in pool])
    assert any(r.score < 1 for r in s.ranked)
    top = s.top
    assert top.verdict == "splits"  # where some problem splits the candidates, the top one does
    truth = true_model_key(config.complete, config.removed, ModelSpace(incomplete, config.max_arity))
    [truth_file] = [c.file for c in cs.candidates if c.model.key == truth]
    [predicted] = [t for t in top.teachers if t.model == truth_file]
    name, problem, _ = next(entry for entry in pool if entry[0] == top.name)
    _, extra = teacher_traces(config.complete, frozenset(config.removed), [(name, problem)], BuiltinPlanner())
    again = learn(incomplete, traces + extra, config.settings("ss"))
    file_of = {c.model.key: c.file for c in cs.candidates}
    left = {file_of.get(c.model.key, "new") for c in again.candidates}
    assert set(predicted.best) <= left <= set(predicted.worst)


# --- command line -------------------------------------------------------------------


@pytest.fixture
def coffee_dir(tmp_path):
    incomplete, _traces, cs = coffee()
    write_candidates(tmp_path / "candidates", cs)
    from concretize.strips.pddl_io import problem_to_pddl

    paths = []
    for p in problems(incomplete):
        path = tmp_path / f"{p.name}.pddl"
        path.write_text(problem_to_pddl(p, incomplete))
        paths.append(str(path))
    return tmp_path, paths


def test_cli_ranks_files_and_prints_json(coffee_dir, capsys):
    d, paths = coffee_dir
    assert main(["suggest", "--candidates", str(d / "candidates"), "--problems", *paths, "--top", "2", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["problems"] == 4 and out["useless"] == 1
    assert [r["problem"].rsplit("/", 1)[-1] for r in out["ranking"]] == ["coffee-2.pddl", "coffee-4.pddl"]
    assert out["ranking"][0]["score"] == 0.5 and out["ranking"][0]["verdict"] == "splits"
    assert main(["suggest", "--candidates", str(d / "candidates"), "--problems", *paths]) == 0
    text = capsys.readouterr().out
    assert "useless: every candidate behaves the same on it" in text
    assert "splits on ties" in text


@pytest.mark.slow
def test_cli_generates_a_pool_and_writes_it(tmp_path, capsys):
    config = configuration("rovers-soil")
    planner = BuiltinPlanner()
    incomplete, traces = teacher_traces(
        config.complete, frozenset(config.removed), instances(config, planner).traces[:1], planner
    )
    write_candidates(tmp_path / "c", learn(incomplete, traces, config.settings("ss")))
    argv = ["suggest", "--candidates", str(tmp_path / "c"), "--generate", "rovers", "--count", "3", "--seed", "5"]
    assert main([*argv, "--out", str(tmp_path / "pool")]) == 0
    out = capsys.readouterr().out
    assert "ranked 3 problem(s) against 7 candidate(s)" in out
    names = sorted(p.name for p in (tmp_path / "pool").iterdir())
    assert names == [".concretize.json", "p01.pddl", "p02.pddl", "p03.pddl"]  # written whole, by outputs.py
    parse_problem(tmp_path / "pool" / "p01.pddl", config.complete)  # written for the teacher, in M*


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--top", "0"], "--top must be at least 1"),
        (["--out", "x"], "--count, --seed and --out go with --generate"),
        (["--count", "3"], "--count, --seed and --out go with --generate"),
    ],
)
def test_cli_bad_options_are_one_line_errors(coffee_dir, capsys, extra, message):
    d, paths = coffee_dir
    assert main(["suggest", "--candidates", str(d / "candidates"), "--problems", *paths, *extra]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_cli_generate_refuses_a_domain_that_is_not_the_benchmark(coffee_dir, capsys):
    d, _ = coffee_dir
    assert main(["suggest", "--candidates", str(d / "candidates"), "--generate", "rovers", "--count", "2"]) == 2
    assert "is not the rovers domain with some predicates removed" in capsys.readouterr().err
    assert main(["suggest", "--candidates", str(d / "candidates"), "--generate", "blocks"]) == 2
    assert "unknown benchmark 'blocks'" in capsys.readouterr().err


def test_cli_unprojected_problem_is_reported(coffee_dir, capsys):
    d, _ = coffee_dir
    bad = d / "bad.pddl"
    bad.write_text("(define (problem bad) (:domain coffee) (:objects c1 - cup) (:init (clean c1)) (:goal (full c1)))")
    assert main(["suggest", "--candidates", str(d / "candidates"), "--problems", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "bad.pddl" in err and "projected" in err


def _random_case(seed: int):
    """A random tiny domain (as test_random_domains.py draws them) with >= 2 candidates after one trace, and a pool."""
    from concretize.errors import ConcretizeError
    from concretize.strips.pddl_io import parse_domain_text

    from random_cases import random_domain, random_problem

    rng = random.Random(seed)
    for _ in range(30):
        text, types, preds = random_domain(rng)
        try:
            domain = parse_domain_text(text)
            problems = [parse_problem_text(random_problem(rng, types, preds, i), domain) for i in range(4)]
        except ConcretizeError:
            continue
        solved = [(p, BuiltinPlanner().solve(Instance(domain, p)).answer()) for p in problems]
        solved = [(p, s) for p, s in solved if s is not None and s.cost <= 5]
        in_goals = {a.predicate for p, _ in solved for a in p.goal}
        removable = [p.name for p in domain.predicates if p.name not in in_goals]
        if len(solved) < 2 or not removable:
            continue
        removed = frozenset(rng.sample(removable, min(len(removable), rng.randint(1, 2))))
        try:
            incomplete, traces = teacher_traces(domain, removed, [("t", solved[0][0])], BuiltinPlanner())
        except ConcretizeError:
            continue
        settings = LearnSettings(
            method="ss", max_arity=rng.randint(0, 2), max_changes=3, max_predicates=1, init_facts=rng.randint(0, 1)
        )
        cs = learn(incomplete, traces, settings)
        if len(cs.candidates) < 2 or not cs.complete:
            continue
        return cs, [project_problem(p, removed) for p, _ in solved[1:]]
    return None


# Seeds with splitting problems (0, 5, 22), problems that split on ties only (1, 19, 33) and start facts (22, 33);
# the ones of a second or more are marked slow.
RANDOM_SEEDS = [pytest.param(s, marks=pytest.mark.slow) if s in (0, 1, 33) else s for s in (0, 1, 5, 19, 22, 33)]


@pytest.mark.parametrize("seed", RANDOM_SEEDS)
def test_scores_equal_a_brute_force_on_random_domains(seed):
    case = _random_case(seed)
    if case is None:
        pytest.skip("no random case with two candidates in 30 tries")
    cs, pool = case
    for r in suggest(cs, pool).ranked:
        assert (r.score, r.best, r.expected_survivors) == brute_force(cs, r.problem), r.name


# --- the time limit ---------------------------------------------------------------


def test_a_time_limit_ranks_the_problems_scored_and_names_the_others(monkeypatch):
    """Each problem costs 10 s of a fake clock: with 15 s, two are scored, the last two are named unscored."""
    import concretize.teaching.suggest as module

    incomplete, _traces, cs = coffee()
    pool = problems(incomplete)
    full = suggest(cs, pool)
    clock = [0.0]
    real_score = module._score

    def ten_seconds_each(*args):
        score = real_score(*args)
        clock[0] += 10.0
        return score

    import concretize.planning.outcome as budgets

    monkeypatch.setattr(module, "time", SimpleNamespace(perf_counter=lambda: clock[0]))
    monkeypatch.setattr(budgets, "time", SimpleNamespace(perf_counter=lambda: clock[0]))  # the Budget's clock
    monkeypatch.setattr(module, "_score", ten_seconds_each)
    partial = suggest(cs, pool, time_limit=15)
    assert partial.stop_reason == "time limit of 15 s"
    assert not partial.complete and partial.unscored == ["coffee-3", "coffee-4"]
    assert sorted(r.name for r in partial.ranked) == ["coffee-1", "coffee-2"]
    assert [by_name(partial)[n].score for n in ("coffee-1", "coffee-2")] == [
        by_name(full)[n].score for n in ("coffee-1", "coffee-2")
    ]
    assert full.complete and full.unscored == [] and suggest(cs, pool, time_limit=600).ranked == full.ranked


def test_cli_time_limit_gives_a_partial_ranking_and_exit_code_3(coffee_dir, capsys):
    d, paths = coffee_dir
    args = ["suggest", "--candidates", str(d / "candidates"), "--problems", *paths, "--time-limit", "1e-9"]
    assert main(args) == 3
    out = capsys.readouterr().out
    assert out.startswith("partial: the time limit of 1e-09 s was reached; 4 problem(s) not scored")
    assert main([*args, "--json"]) == 3
    report = json.loads(capsys.readouterr().out)
    assert report["complete"] is False and len(report["unscored"]) == 4 and report["ranking"] == []
    assert main(["suggest", "--candidates", str(d / "candidates"), "--problems", *paths, "--time-limit", "0"]) == 2
    assert "--time-limit must be positive and finite, got 0" in capsys.readouterr().err



# --- the planner of the model test ----------------------------------------------------


@pytest.mark.slow
def test_the_model_test_searches_with_the_planner_chosen_and_the_ranking_stays(monkeypatch):
    """Robot packing (as above): a portfolio that hands every C3 search to Fast Downward at once gives the
    builtin planner's ranking from Fast Downward's answers."""
    import concretize.teaching.suggest as module
    from concretize.data import data_path, demonstrations
    from concretize.planning.backends import AutoPlanner

    complete = parse_domain(data_path("robot_packing", "domain.pddl"))
    removed = frozenset({"not_fragile"})
    demos = demonstrations("robot_packing", ("train1", "train2"), complete)
    incomplete, traces = demonstrated_traces(complete, removed, demos, BuiltinPlanner())
    cs = learn(incomplete, traces, LearnSettings(method="ss", init_facts=2, max_arity=1))
    scenario = project_problem(parse_problem(data_path("robot_packing", "scenario.pddl"), complete), removed)
    expected = suggest(cs, [scenario]).ranked
    made = []

    def every_search_to_fd(name):
        assert name == "auto"
        made.append(AutoPlanner(engine="fd", expansions=0))
        return made[-1]

    monkeypatch.setattr(module, "make_planner", every_search_to_fd)
    assert suggest(cs, [scenario], planner="auto").ranked == expected
    [planner] = made
    assert planner._engine is not None and planner._engine.calls >= 10  # C3's searches (20) went to Fast Downward
