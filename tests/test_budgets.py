"""Budgets checked where the work is (issue 25, item 12): a tiny limit on a huge setting stops the command
with exit 3 and a partial result marked so, or refuses the setting up front with a clear error (exit 2).

Each case is written so that the unchecked work would run for minutes (a hang for the test); the
assertion on time is the budget the result itself reports (learning's own clock), plus a generous
bound on the wall clock that only a hang would pass (this is not a speed test: benchmarks/ are)."""

from __future__ import annotations

import json
import time
from pathlib import Path

import pytest

from concretize.cli import main

from helpers import packing_cli_dir

LIMIT = 0.5
HANG = 30.0  # seconds of wall clock only a hang passes


@pytest.fixture(scope="module")
def packing(tmp_path_factory) -> Path:
    """Packing traces without not_fragile (M~ fails them), their candidates and the projected demo problem."""
    return packing_cli_dir(tmp_path_factory.mktemp("packing"))


def _learn(tmp_path, packing, *options) -> tuple[int, dict, float]:
    out = tmp_path / "cand"
    start = time.perf_counter()
    code = main(["learn", "--traces", str(packing / "t"), "--out", str(out), "--time-limit", str(LIMIT), *options])
    wall = time.perf_counter() - start
    manifest = json.loads((out / "manifest.json").read_text()) if (out / "manifest.json").exists() else {}
    return code, manifest, wall


@pytest.mark.parametrize(
    "options",
    [
        ["--method", "bf", "--max-predicates", "1000", "--max-changes", "1000"],  # counting the levels: minutes
        ["--method", "bf", "--max-changes", "1000000"],
    ],
)
def test_learn_bf_with_huge_bounds_stops_at_its_time_limit(tmp_path, capsys, packing, options):
    """Counting the levels of 1,000 predicates took minutes before the clock was read; a million changes
    walked a million empty levels (now: no level past what the predicates can hold; the search completes)."""
    code, manifest, wall = _learn(tmp_path, packing, *options)
    out = capsys.readouterr().out
    if "--max-predicates" in options:
        assert code == 3, out
        assert "complete          no: time limit of " in out  # (main prints 0.499999 s since its noise pass)
        assert manifest["stats"]["complete"] is False
    else:
        assert code == 0 and manifest["stats"]["complete"] is True
    assert manifest["stats"]["seconds"] <= LIMIT + 1.0
    assert wall < HANG


def test_learn_with_a_million_unknown_start_facts_runs_as_with_as_many_as_there_are_atoms(tmp_path, packing):
    """--init-facts 1000000 looped over a million empty completion sizes in every model test."""
    code, manifest, wall = _learn(tmp_path, packing, "--init-facts", "1000000")
    assert code in (0, 3)
    assert manifest["stats"]["seconds"] <= LIMIT + 1.0
    assert wall < HANG


def test_completions_are_made_lazily_with_the_budget_checked(tmp_path):
    """The model test's completions of one size come one by one, `check` called as they come."""
    from concretize.learning.modeltest import ModelTester

    calls = []

    class Stop(Exception):
        pass

    def check():
        calls.append(1)
        if len(calls) > 2:
            raise Stop

    tester = ModelTester.__new__(ModelTester)
    tester.check = check

    class Patch:
        def precondition_atoms(self):
            return (1 << 40) - 1  # 40 atoms: 40 choose 20 completions of size 20

    with pytest.raises(Stop):
        for _ in tester.completions(Patch(), 20):
            pass
    assert len(calls) == 3


def test_plan_refuses_a_sample_too_large_to_hold_before_drawing(tmp_path, capsys, packing):
    problem = packing / "projected" / "demo.pddl"
    argv = ["plan", "--candidates", str(packing / "cand"), "--problem", str(problem), "--out",
            str(tmp_path / "x.plan"), "--samples", "100000000", "--time-limit", "5"]  # fmt: skip
    start = time.perf_counter()
    assert main(argv) == 2
    assert time.perf_counter() - start < HANG
    assert capsys.readouterr().err == (
        "concretize: error: --samples must be at most 200,000 (drawn worlds are held at once), got 100000000\n"
    )


@pytest.mark.parametrize("command", ["plan", "compile"])
def test_exact_worlds_beyond_what_fits_are_refused_before_they_are_built(tmp_path, capsys, packing, monkeypatch,
                                                                         command):  # fmt: skip
    """--max-worlds 1000000000 with powerset completions died with MemoryError after 45 s."""
    import concretize.robust.worlds as worlds

    monkeypatch.setattr(worlds, "MOST_WORLDS", 1)  # this directory's population is small: hold one world at most
    problem = packing / "projected" / "demo.pddl"
    argv = [command, "--candidates", str(packing / "cand"), "--problem", str(problem), "--out",
            str(tmp_path / "x"), "--init-completions", "powerset", "--max-worlds", "1000000000",
            "--samples", "1"]  # fmt: skip
    if command == "compile":
        argv += ["--threshold", "0.5"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("concretize: error: --max-worlds 1,000,000,000 asks for all ") and err.count("\n") == 1
    assert "more than the 1 that can be held at once; give at most 1 (beyond it the worlds are sampled)" in err


def test_suggest_stops_drawing_a_generated_pool_at_its_time_limit(tmp_path, capsys, monkeypatch, packing):
    """suggest --generate rovers --count 100000 --time-limit 5 drew the whole pool before reading the clock."""
    from concretize.evaluation import teaching

    drawn = teaching.problem_stream

    def slow_stream(*args, **kwargs):  # an endless generator, each problem 10 ms: 100,000 take 1,000 s
        while True:
            for item in drawn(*args, **kwargs):
                time.sleep(0.01)
                yield (f"{item[0]}-{time.perf_counter_ns()}", item[1].__class__(**{
                    **item[1].__dict__, "name": f"{item[1].name}-{time.perf_counter_ns()}"}))  # fmt: skip

    monkeypatch.setattr(teaching, "problem_stream", slow_stream)
    monkeypatch.setattr(teaching, "MAX_REPEATS", 10**9)
    capsys.readouterr()
    start = time.perf_counter()
    code = main(["suggest", "--candidates", str(packing / "cand"), "--generate", "packing", "--count", "100000",
                 "--time-limit", str(LIMIT)])  # fmt: skip
    wall = time.perf_counter() - start
    out = capsys.readouterr().out
    assert code == 3, out
    assert out.startswith("partial: the time limit of 0.5 s was reached while drawing the pool: ")
    assert wall < LIMIT + HANG


def test_solve_stops_at_its_time_limit_inside_a_long_heuristic_evaluation(tmp_path, capsys):
    """solve had no --time-limit; the builtin A* checked its budget between expansions only, and one LM-cut
    evaluation of a chain of 400 rooms is hundreds of cuts (seconds)."""
    n = 400
    (tmp_path / "d.pddl").write_text(
        "(define (domain chain) (:requirements :strips :typing) (:types room)"
        " (:predicates (at ?r - room) (connected ?a ?b - room) (visited ?r - room))"
        " (:action move :parameters (?from ?to - room) :precondition (and (at ?from) (connected ?from ?to))"
        " :effect (and (at ?to) (visited ?to) (not (at ?from)))))"
    )
    links = " ".join(f"(connected r{i} r{i + 1}) (connected r{i + 1} r{i})" for i in range(n - 1))
    (tmp_path / "p.pddl").write_text(
        f"(define (problem c) (:domain chain) (:objects {' '.join(f'r{i}' for i in range(n))} - room)"
        f" (:init (at r0) {links}) (:goal (visited r{n - 1})))"
    )
    capsys.readouterr()
    start = time.process_time()
    code = main(["solve", str(tmp_path / "d.pddl"), str(tmp_path / "p.pddl"), "--time-limit", str(LIMIT)])
    cpu = time.process_time() - start
    assert code == 3
    assert capsys.readouterr().out == (
        "partial: the search stopped at its time limit of 0.5 s without a plan (none proven either)\n"
    )
    assert cpu < LIMIT + 2.0  # parsing and grounding included


CHAIN_DOMAIN = (
    "(define (domain chain) (:requirements :strips :typing) (:types room)"
    " (:predicates (at ?r - room) (connected ?a ?b - room) (visited ?r - room) (open ?r - room))"
    " (:action move :parameters (?from ?to - room) :precondition (and (at ?from) (connected ?from ?to) (open ?to))"
    " :effect (and (at ?to) (visited ?to) (not (at ?from)))))"
)


def _chain_problem(name: str, n: int) -> str:
    links = " ".join(f"(connected r{i} r{i + 1}) (connected r{i + 1} r{i})" for i in range(n - 1))
    rooms = " ".join(f"r{i}" for i in range(n))
    opened = " ".join(f"(open r{i})" for i in range(n))
    return (f"(define (problem {name}) (:domain chain) (:objects {rooms} - room)"
            f" (:init (at r0) {links} {opened}) (:goal (visited r{n - 1})))")  # fmt: skip


def test_traces_stops_at_its_time_limit_and_writes_the_traces_made_marked_partial(tmp_path, capsys):
    """traces had no --time-limit: a chain of 400 rooms is seconds of LM-cut per evaluation. The small
    problem before it is a trace; the large one is named as not made; learn says the directory is partial."""
    (tmp_path / "d.pddl").write_text(CHAIN_DOMAIN)
    (tmp_path / "small.pddl").write_text(_chain_problem("small", 3))
    (tmp_path / "large.pddl").write_text(_chain_problem("large", 400))
    out = tmp_path / "t"
    argv = ["traces", "--domain", str(tmp_path / "d.pddl"), "--remove", "open", str(tmp_path / "small.pddl"),
            str(tmp_path / "large.pddl"), "--out", str(out), "--time-limit", str(LIMIT)]  # fmt: skip
    start = time.process_time()
    assert main(argv) == 3
    assert time.process_time() - start < LIMIT + HANG
    printed = capsys.readouterr().out
    assert printed.startswith(
        "partial: traces stopped at its time limit of 0.5 s at problem 'large'; 1 of 2 trace(s) made, not made: large\n"
    )
    assert sorted(p.name for p in out.iterdir()) == [".concretize.json", "domain.pddl", "small.pddl", "small.plan"]
    marker = json.loads((out / ".concretize.json").read_text())
    assert marker["partial"] == {"stop_reason": "time limit of 0.5 s", "not_made": ["large"]}
    assert main(["learn", "--traces", str(out), "--out", str(tmp_path / "c")]) == 0
    assert capsys.readouterr().out.startswith(
        f"note: {out} is a partial trace directory (`traces` stopped at its time limit of 0.5 s); "
        "problem(s) not made: large\n"
    )


@pytest.mark.parametrize("plans", [False, True])
def test_traces_past_its_memory_limit_writes_nothing_when_no_trace_was_made(tmp_path, capsys, packing, plans):
    from concretize.data import data_path

    D = "robot_packing"
    problems = [str(data_path(D, f"train{k}.pddl")) for k in (1, 2)]
    argv = ["traces", "--domain", str(data_path(D, "domain.pddl")), "--remove", "not_fragile", *problems,
            "--out", str(tmp_path / "t"), "--memory-limit", "1"]  # fmt: skip
    if plans:
        argv += ["--plans", str(data_path(D))]
    assert main(argv) == 3
    assert capsys.readouterr().out == (
        "partial: traces stopped at its memory limit of 1 MiB at problem 'train1'; 0 of 2 trace(s) made, "
        f"not made: train1 train2\nnothing written to {tmp_path / 't'}\n"
    )
    assert not (tmp_path / "t").exists()


def test_plan_stops_at_its_memory_limit_with_the_incumbent_marked_partial(tmp_path, capsys, packing):
    """plan had no --memory-limit (a world set's search grows its open list without bound)."""
    out = tmp_path / "x.plan"
    argv = ["plan", "--candidates", str(packing / "cand"), "--problem", str(packing / "projected" / "demo.pddl"),
            "--out", str(out), "--memory-limit", "1"]  # fmt: skip
    assert main(argv) == 3
    assert "(search stopped by the memory limit of 1 MiB, not proven optimal)" in capsys.readouterr().out
    report = json.loads((tmp_path / "x.plan.json").read_text())
    assert report["complete"] is False and report["stop_reason"] == "memory limit of 1 MiB"
    assert out.exists()


@pytest.mark.parametrize("limit", [["--memory-limit", "1"], ["--time-limit", "0.0001"]])
def test_compile_stops_at_its_budget_and_writes_nothing(tmp_path, capsys, packing, limit):
    """compile had neither limit; its initial action is quadratic in the outcomes (4096 worlds: 8.4 million
    conditions), so a budget must bind inside it."""
    out = tmp_path / "c"
    argv = ["compile", "--candidates", str(packing / "cand"), "--problem", str(packing / "projected" / "demo.pddl"),
            "--out", str(out), "--threshold", "0.5", *limit]  # fmt: skip
    assert main(argv) == 3
    reason = "memory limit of 1 MiB" if "--memory-limit" in limit else "time limit of 0.0001 s"
    assert capsys.readouterr().out == f"partial: compile stopped at its {reason}; nothing written to {out}\n"
    assert not out.exists()


def test_compile_checks_its_budget_inside_the_quadratic_initial_action(packing):
    from concretize.learning.candidates import read_candidates
    from concretize.planning.outcome import Budget, BudgetStop
    from concretize.robust.compile_pff import compile_worlds
    from concretize.robust.worlds import build_worlds
    from concretize.strips.pddl_io import parse_problem

    cs = read_candidates(packing / "cand")
    ws = build_worlds(cs, parse_problem(packing / "projected" / "demo.pddl", cs.incomplete))
    calls = []

    class Counting(Budget):
        def check(self):
            calls.append(1)
            if len(calls) > 1:
                raise BudgetStop("counted")

    with pytest.raises(BudgetStop):
        compile_worlds(ws, 0.5, Counting())
    assert compile_worlds(ws, 0.5).actions  # unbudgeted, it completes


def test_compile_refuses_an_initial_action_too_large_to_write(tmp_path, capsys, packing, monkeypatch):
    import concretize.robust.compile_pff as pff

    monkeypatch.setattr(pff, "MAX_GUARD_LITERALS", 100)
    argv = ["compile", "--candidates", str(packing / "cand"), "--problem", str(packing / "projected" / "demo.pddl"),
            "--out", str(tmp_path / "c"), "--threshold", "0.5"]  # fmt: skip
    assert main(argv) == 2
    assert capsys.readouterr().err == (
        "concretize: error: the compiled problem would choose among 32 outcomes, and its initial action would hold "
        "496 conditions (each outcome's guard names every earlier one), more than the 100 concretize writes; give "
        "--max-worlds and --samples below 14\n"
    )


def test_suggest_stops_at_its_memory_limit(tmp_path, capsys, packing):
    problem = str(packing / "projected" / "demo.pddl")
    assert main(["suggest", "--candidates", str(packing / "cand"), "--problems", problem, "--memory-limit", "1"]) == 3
    assert capsys.readouterr().out.startswith(
        f"partial: the memory limit of 1 MiB was reached; 1 problem(s) not scored and left out of the ranking: "
        f"{problem}\n"
    )


def test_suggest_settle_honours_its_budget(tmp_path, capsys, packing):
    """--settle planned and judged without any limit (--time-limit was ignored)."""
    problem = str(packing / "projected" / "demo.pddl")
    argv = ["suggest", "--candidates", str(packing / "cand"), "--problems", problem, "--settle", problem,
            "--memory-limit", "1", "--json"]  # fmt: skip
    assert main(argv) == 3
    out = json.loads(capsys.readouterr().out)
    assert out["complete"] is False and out["stop_reason"] == "memory limit of 1 MiB"


@pytest.mark.parametrize("command", ["traces", "compile", "plan", "suggest", "solve", "learn", "run", "evaluate"])
def test_every_long_command_has_both_limits(command, capsys):
    with pytest.raises(SystemExit):
        main([command, "--help"])
    text = capsys.readouterr().out
    assert "--time-limit" in text and "--memory-limit" in text


@pytest.mark.parametrize("limit", [["--time-limit", str(LIMIT)], ["--memory-limit", "1", "--json"]])
def test_evaluate_stops_its_search_for_the_optimum_at_its_budget(tmp_path, capsys, limit):
    """evaluate searched M*'s optimum without any limit (LM-cut on 400 rooms: seconds per evaluation);
    the plan's own judgement is complete, the optimum unknown: exit 3."""
    n = 400
    (tmp_path / "d.pddl").write_text(CHAIN_DOMAIN)
    (tmp_path / "p.pddl").write_text(_chain_problem("c", n))
    (tmp_path / "p.plan").write_text("".join(f"(move r{i} r{i + 1})\n" for i in range(n - 1)))
    argv = ["evaluate", "--true-domain", str(tmp_path / "d.pddl"), "--problem", str(tmp_path / "p.pddl"),
            "--plan", str(tmp_path / "p.plan"), "--planner", "builtin", *limit]  # fmt: skip
    start = time.process_time()
    assert main(argv) == 3
    assert time.process_time() - start < LIMIT + HANG
    out = capsys.readouterr().out
    if "--json" in limit:
        report = json.loads(out)
        assert report["optimum_stopped"] == "memory limit of 1 MiB" and report["optimal_cost"] is None
        assert report["success_ge"] is True and report["success_strict"] is True
    else:
        assert "  optimal cost unknown: its search stopped at the time limit of 0.5 s\n" in out
        assert "  generous execution: goal reached\n" in out


def test_run_stopped_by_a_budget_before_any_candidate_writes_the_partial_set_and_exits_3(tmp_path, capsys, packing):
    """run --memory-limit 1 stopped learning at once and then reported 'the candidate set is empty' as bad
    input (exit 2), writing nothing to --candidates-out."""
    argv = ["run", "--traces", str(packing / "t"), "--problem", str(packing / "projected" / "demo.pddl"),
            "--init-facts", "1", "--out", str(tmp_path / "x.plan"), "--candidates-out", str(tmp_path / "c"),
            "--memory-limit", "1"]  # fmt: skip
    assert main(argv) == 3
    out = capsys.readouterr().out
    assert "partial: learning stopped (memory limit of 1 MiB reached) before it found a candidate; no plan made; " \
           f"wrote the partial candidate set to {tmp_path / 'c'}\n" in out  # fmt: skip
    manifest = json.loads((tmp_path / "c" / "manifest.json").read_text())
    assert manifest["stats"]["complete"] is False and manifest["candidates"] == []
    assert not (tmp_path / "x.plan").exists()


def test_one_way_to_stop_the_budgets_exception_from_a_method_or_a_ranking(packing, monkeypatch):
    """A search method or C3 that raises the Budget's BudgetStop stops learning, and the ranking, with a partial
    result naming its reason (they had exceptions of their own: BudgetExceeded, _TimeUp)."""
    from concretize.api import learn, suggest
    from concretize.learning.methods import context
    from concretize.learning.methods.base import SearchMethod
    from concretize.planning.outcome import Budget, BudgetStop

    def stopped(ctx):
        ctx.found = [()]
        raise BudgetStop("time limit of 3 s")

    monkeypatch.setattr(context, "search_method", lambda name: SearchMethod("ss", "SS", stopped))
    result = learn(None, packing / "t", init_facts=1)
    assert not result.complete and result.stats.stop_reason == "time limit of 3 s"
    assert [c.model.key for c in result.candidates] == [()]
    monkeypatch.undo()

    def past_budget(self):
        raise BudgetStop("memory limit of 7 MiB")

    monkeypatch.setattr(Budget, "check", past_budget)
    ranked = suggest(packing / "cand", [packing / "projected" / "demo.pddl"])
    assert not ranked.complete and ranked.stop_reason == "memory limit of 7 MiB" and not ranked.ranked


@pytest.mark.parametrize("limit", [0.0, -1.0, float("inf"), float("nan")])
def test_every_time_limit_is_checked_alike(packing, limit):
    """learn, robust_plan and suggest refuse the same time limits with the same words (suggest took inf)."""
    from concretize.api import learn, robust_plan, suggest
    from concretize.errors import SettingError

    problem = packing / "projected" / "demo.pddl"
    for call in (lambda: learn(None, packing / "t", time_limit=limit),
                 lambda: robust_plan(packing / "cand", problem, time_limit=limit),
                 lambda: suggest(packing / "cand", [problem], time_limit=limit)):  # fmt: skip
        with pytest.raises(SettingError, match=r"^time_limit must be positive and finite, got "):
            call()


def test_plan_searches_within_one_time_limit_in_all(packing, monkeypatch):
    """The fallback search over the paper's worlds had the whole --time-limit again after the robust search
    had used it up: `plan --time-limit 2` with powerset completions ran 4 to 8 s."""
    from concretize.api import robust_plan
    from concretize.robust import planner

    calls: list[tuple[float, float]] = []  # (when, time limit) of each search
    search = planner.search

    def recording(ws, time_limit=None, *args, **kwargs):
        calls.append((time.perf_counter(), time_limit))
        return search(ws, time_limit, *args, **kwargs)

    monkeypatch.setattr(planner, "search", recording)
    result = robust_plan(packing / "cand", packing / "projected" / "demo.pddl", time_limit=LIMIT, max_expansions=8,
                         init_completions="powerset")  # fmt: skip
    assert not result.complete and len(calls) == 2  # the robust search stopped: the paper's worlds searched too
    (first_at, first), (second_at, second) = calls
    assert first <= LIMIT * 2 / 3  # the robust search keeps a third for the paper's worlds
    deadline = first_at + first * 3 / 2  # the one deadline, which the first search's share was cut from
    # The second search gets what is left of it (or its floor of 0.01 s), whether the first used its share or
    # stopped early at max_expansions; never the whole limit again.
    assert second_at + second <= max(deadline, second_at + 0.01) + 0.005


def test_plan_progress_names_the_default_plan_and_the_paper_worlds_search(packing, monkeypatch):
    """After the robust search stopped, the progress line repeated its last counters while the default plan and
    the search over the paper's worlds ran (elevators: 20 s of 'robust search: ... (the same 17 s later)')."""
    from concretize.api import robust_plan
    from concretize.robust import planner

    monkeypatch.setattr(planner, "PROGRESS_AFTER", 0.0)
    monkeypatch.setattr(planner, "PROGRESS_EVERY", 1)
    lines: list[str] = []
    result = robust_plan(packing / "cand", packing / "projected" / "demo.pddl", time_limit=5, max_expansions=8,
                         init_completions="powerset", progress=lambda info: lines.append(info["line"]))  # fmt: skip
    assert not result.complete
    default = lines.index("default plan: the optimal plan in M~")
    assert default > 0 and all(x.startswith("robust search: expanded ") for x in lines[:default])
    assert lines[default + 1] == "candidate plans: each candidate's optimal plan, valued over the worlds"
    paper = lines[default + 2 :]
    assert paper and all(x.startswith("paper worlds: robust search: expanded ") for x in paper)


def test_the_robust_search_reads_its_budget_at_every_expansion(packing):
    """It was read every 64 expansions, each over every world (with powerset completions, seconds apart)."""
    from concretize.api import read_projected_problem
    from concretize.learning.candidates import read_candidates
    from concretize.robust.planner import search
    from concretize.robust.worlds import build_worlds

    cs = read_candidates(packing / "cand")
    ws = build_worlds(cs, read_projected_problem(packing / "projected" / "demo.pddl", cs), "powerset")
    assert search(ws, max_expansions=3).expanded == 3
