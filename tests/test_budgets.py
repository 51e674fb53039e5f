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

LIMIT = 0.5
HANG = 30.0  # seconds of wall clock only a hang passes


@pytest.fixture(scope="module")
def packing(tmp_path_factory) -> Path:
    """Packing traces without not_fragile (M~ fails them), their candidates and the projected demo problem."""
    from concretize.data import data_path

    d = tmp_path_factory.mktemp("packing")
    problems = [str(data_path("packing", f"{n}.pddl")) for n in ("paper", "train2")]
    domain, demo = str(data_path("packing", "domain.pddl")), str(data_path("packing", "demo.pddl"))
    assert main(["traces", "--domain", domain, "--remove", "not_fragile", *problems, "--out", str(d / "t")]) == 0
    assert main(["learn", "--traces", str(d / "t"), "--init-facts", "1", "--out", str(d / "cand")]) == 0
    assert main(["remove", "--predicates", "not_fragile", domain, demo, "--out", str(d / "projected")]) == 0
    return d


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
