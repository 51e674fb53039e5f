"""The compiled engines (Fast Downward, SymK) and the portfolio behind the one planner interface.

Each exit code the project relies on is checked twice: produced by the real binary where a
task makes it so, and mapped through a stand-in binary that exits with the code, so that the
table of each wheel's `driver/returncodes.py` codes is tested whole.
"""

from __future__ import annotations

import stat
import time
from pathlib import Path

import pytest

from concretize.errors import PlannerError
from concretize.planning import fd as engines
from concretize.planning.backends import AutoPlanner, BuiltinPlanner, Instance, make_planner
from concretize.planning.execution import execute
from concretize.planning.outcome import Budget, PlannerLimit, Status
from concretize.strips.pddl_io import parse_domain, parse_domain_text, parse_problem, parse_problem_text

from conftest import ipc

CYCLE = (
    "(define (problem cycle) (:domain BLOCKS) (:objects a b c - block)"
    " (:init (clear a) (clear b) (clear c) (ontable a) (ontable b) (ontable c) (handempty))"
    " (:goal (and (on a b) (on b a))))"
)

# A problem that lists the domain's constant among its objects: Fast Downward's translator
# refuses "duplicate objects", the builtin planner reads both as one (issue 23).
DUP_DOMAIN = """(define (domain dup) (:requirements :strips :typing) (:types place) (:constants home - place)
  (:predicates (at ?p - place) (road ?a ?b - place))
  (:action go :parameters (?a ?b - place) :precondition (and (at ?a) (road ?a ?b))
    :effect (and (at ?b) (not (at ?a)))))"""
DUP_PROBLEM = """(define (problem dup1) (:domain dup) (:objects home shop - place)
  (:init (at shop) (road shop home)) (:goal (at home)))"""


@pytest.fixture(scope="module", params=["fd", "symk"])
def engine(request):
    planner = make_planner(request.param)
    yield planner
    planner.close()


@pytest.fixture(scope="module")
def rovers_p03() -> Instance:
    domain = parse_domain(ipc("rovers"))
    return Instance(domain, parse_problem(ipc("rovers", "p03.pddl"), domain))


def test_a_plan_exits_0_and_the_bound_is_exclusive(engine, rovers_p03):
    found = engine.solve(rovers_p03, bound=12)
    assert found.status is Status.PLAN and found.answer().cost == 11
    assert engine.solve(rovers_p03).answer().cost == 11
    # Fast Downward proves "none within the bound" with 13, SymK's sym_bd with 12
    assert engine.solve(rovers_p03, bound=11).status is Status.NONE


def test_an_unsolvable_task_is_proven_unsolvable(engine):
    domain = parse_domain(ipc("blocksworld"))
    inst = Instance(domain, parse_problem_text(CYCLE, domain))
    for bound in (None, 100):
        outcome = engine.solve(inst, bound=bound)
        assert outcome.status is Status.NONE and outcome.answer() is None


def test_duplicate_objects_are_normalised_before_the_translator(engine):
    domain = parse_domain_text(DUP_DOMAIN)
    inst = Instance(domain, parse_problem_text(DUP_PROBLEM, domain))
    assert engine.solve(inst).answer().steps == (("go", ("shop", "home")),)
    assert BuiltinPlanner().solve(inst).answer().steps == (("go", ("shop", "home")),)


def test_symk_runs_out_of_memory_with_exit_22_below_its_cudd_tables(rovers_p03):
    planner = make_planner("symk")
    try:
        outcome = planner.solve(rovers_p03, bound=11, budget=Budget(memory_mib=30))  # its tables start at ~40 MiB
    finally:
        planner.close()
    assert outcome.status is Status.MEMORY
    with pytest.raises(PlannerLimit, match="memory limit of 30 MiB"):
        outcome.answer()


def _stand_in(tmp_path, code: int):
    """A binary that reads its input and exits with `code`, as every search of the engine."""
    path = tmp_path / f"exit{code}"
    path.write_text(f"#!/bin/sh\ncat > /dev/null\nexit {code}\n")
    path.chmod(path.stat().st_mode | stat.S_IEXEC)
    return path


@pytest.mark.parametrize(
    ("kind", "code", "status"),
    [
        ("fd", 11, Status.NONE),
        ("fd", 12, None),  # A* is complete: "unsolved, incomplete" would be no proof, so it is an error
        ("fd", 13, Status.NONE),
        ("fd", 22, Status.MEMORY),
        ("fd", 23, Status.TIME),
        ("fd", 24, Status.MEMORY),
        ("fd", 34, Status.UNSUPPORTED),
        ("fd", 35, None),
        ("symk", 11, Status.NONE),
        ("symk", 12, Status.NONE),
        ("symk", 13, None),  # not a code of SymK's returncodes.py
        ("symk", 22, Status.MEMORY),
        ("symk", 23, Status.TIME),
        ("symk", 34, Status.UNSUPPORTED),
        ("symk", 1, None),  # a plan and out of memory: only a portfolio or an anytime search says so
    ],
)
def test_every_exit_code_is_mapped_explicitly(tmp_path, rovers_p03, kind, code, status):
    engine = engines.FastDownward() if kind == "fd" else engines.SymK()
    engine.binary = _stand_in(tmp_path, code)
    try:
        if status is None:
            with pytest.raises(PlannerError, match=f"exit code {code}"):
                engine.solve(rovers_p03.domain, rovers_p03.problem, 11)
            return
        result = engine.solve(rovers_p03.domain, rovers_p03.problem, 11)
    finally:
        engine.close()
    assert result.status is status and result.steps is None
    if status is Status.UNSUPPORTED and kind == "fd":
        assert result.search == "astar(blind(), bound=11)"  # LM-cut unsupported: blind search tried next


def test_a_timed_out_engine_is_a_stop_not_a_proof(tmp_path, rovers_p03):
    path = tmp_path / "slow"
    path.write_text("#!/bin/sh\nsleep 5\nexit 12\n")
    path.chmod(path.stat().st_mode | stat.S_IEXEC)
    engine = engines.SymK()
    engine.binary = path
    try:
        result = engine.solve(rovers_p03.domain, rovers_p03.problem, 11, Budget.within(0.2))
    finally:
        engine.close()
    assert result.status is Status.TIME


def test_the_portfolio_answers_in_process_within_its_expansions_and_hands_over_the_rest(rovers_p03):
    small = AutoPlanner(expansions=100_000)
    assert small.solve(rovers_p03, bound=11).status is Status.NONE
    assert small.handed_over == 0 and small._engine is None  # the engine was never started
    tiny = AutoPlanner(expansions=1)
    try:
        outcome = tiny.solve(rovers_p03, bound=11)
        assert outcome.status is Status.NONE and outcome.planner == "SymK"
        assert tiny.handed_over == 1
        assert tiny.solve(rovers_p03).answer().cost == 11
    finally:
        tiny.close()


def test_the_portfolio_hands_over_after_its_cpu_seconds_whatever_expansions_are_left(rovers_p03, monkeypatch):
    from concretize.planning import backends

    auto = AutoPlanner()
    assert auto.expansions_for(rovers_p03.search) > 16 and auto.seconds_for(rovers_p03.search) == backends.AUTO_SECONDS
    assert auto.solve(rovers_p03, bound=11).status is Status.NONE and auto.handed_over == 0  # in process
    monkeypatch.setattr(backends, "AUTO_SECONDS", 0.0)  # past its CPU share at its first expansion
    try:
        outcome = auto.solve(rovers_p03, bound=11)
        assert outcome.status is Status.NONE and outcome.planner == "SymK" and auto.handed_over == 1
    finally:
        auto.close()
    assert AutoPlanner(expansions=100_000).seconds_for(rovers_p03.search) is None  # a count given: it alone decides



def test_a_question_handed_over_gets_a_short_share_until_one_is_answered_in_process(rovers_p03, monkeypatch):
    """`auto` gives a bounded question whose last call it handed over only AUTO_MIN_EXPANSIONS (and
    AUTO_AGAIN_SECONDS), its full share again once a call is answered in process or every AUTO_PROBE-th
    hand-over in a row; other questions, and calls without a key, keep theirs."""
    from concretize.planning import backends

    auto = AutoPlanner()
    search = rovers_p03.search
    full = auto.expansions_for(search, "q")
    assert full > backends.AUTO_MIN_EXPANSIONS and auto.seconds_for(search, "q") == backends.AUTO_SECONDS
    auto.handed("q", True)
    assert auto.expansions_for(search, "q") == backends.AUTO_MIN_EXPANSIONS
    assert auto.seconds_for(search, "q") == backends.AUTO_AGAIN_SECONDS
    assert auto.expansions_for(search, "other") == auto.expansions_for(search) == full
    for _ in range(backends.AUTO_PROBE - 1):
        auto.handed("q", True)
    assert auto.expansions_for(search, "q") == full  # the probe
    auto.handed("q", True)
    assert auto.expansions_for(search, "q") == backends.AUTO_MIN_EXPANSIONS
    auto.handed("q", False)
    assert auto.expansions_for(search, "q") == full
    assert AutoPlanner(expansions=7).expansions_for(search, "q") == 7  # a count given: it alone decides

    # through `solve`: the bounded question (the problem's name, the bound) handed over once; its proof takes
    # the builtin A* 10 expansions
    monkeypatch.setattr(backends, "AUTO_AGAIN_SECONDS", 10.0)  # the count alone decides below
    monkeypatch.setattr(backends, "AUTO_SECONDS", 0.0)
    try:
        assert auto.solve(rovers_p03, bound=11).planner == "SymK" and auto.handed_over == 1
        monkeypatch.setattr(backends, "AUTO_SECONDS", 10.0)
        monkeypatch.setattr(backends, "AUTO_MIN_EXPANSIONS", 5)
        before = auto.expanded
        assert auto.solve(rovers_p03, bound=11).status is Status.NONE and auto.handed_over == 2  # 5, not 215
        assert auto.expanded - before == 6
        assert auto.solve(rovers_p03, bound=12).planner == "auto" and auto.handed_over == 2  # another question
        monkeypatch.setattr(backends, "AUTO_MIN_EXPANSIONS", 16)
        assert auto.solve(rovers_p03, bound=11).planner == "auto" and auto.handed_over == 2  # in process
        monkeypatch.setattr(backends, "AUTO_MIN_EXPANSIONS", 5)
        assert auto.solve(rovers_p03, bound=11).planner == "auto" and auto.handed_over == 2  # its full share again
    finally:
        auto.close()

# --- the race of C3's hand-overs: SymK against Fast Downward's bounded greedy search and A* ---------


def _script(tmp_path, name: str, body: str):
    """A stand-in search binary: reads its input, then runs `body` (shell)."""
    path = tmp_path / name
    path.write_text(f"#!/bin/sh\ncat > /dev/null\n{body}\n")
    path.chmod(path.stat().st_mode | stat.S_IEXEC)
    return path


def _race(symk=None, greedy=None, astar=None):
    race = engines.Race()
    if symk is not None:
        race.binary = symk
    for name, binary in (("greedy", greedy), ("astar", astar)):
        if binary is not None:
            race.binaries[name] = binary
    return race


SLOW = "sleep 30\nexit 12"
# each runner's ends that are no answer (its stops, and the greedy search's exhaustion)
NO_ANSWER = [(r.name, c) for r in engines.RUNNERS for c, status in r.codes.items() if status is Status.UNSUPPORTED]


def test_a_race_takes_the_greedy_plan_without_waiting_for_symk(tmp_path, rovers_p03):
    race = _race(symk=_script(tmp_path, "slow", SLOW), astar=_script(tmp_path, "astar", SLOW))
    start = time.perf_counter()
    try:
        result = race.solve(rovers_p03.domain, rovers_p03.problem, 14)
    finally:
        race.close()
    assert time.perf_counter() - start < 20  # SymK's stand-in was killed, not waited for
    assert result.status is Status.PLAN and race.wins == {"greedy": 1}
    task = rovers_p03.task
    steps = [task.action(op, args) for op, args in result.steps]
    assert execute(task, steps).strictly_valid and 11 <= sum(a.cost for a in steps) == result.cost < 14


def test_a_race_takes_fast_downwards_astar_plan_and_proof_without_waiting_for_symk(tmp_path, rovers_p03):
    race = _race(symk=_script(tmp_path, "slow", SLOW), greedy=_script(tmp_path, "nothing", "exit 12"))
    start = time.perf_counter()
    try:
        found = race.solve(rovers_p03.domain, rovers_p03.problem, 14)
        proof = race.solve(rovers_p03.domain, rovers_p03.problem, 11)
    finally:
        race.close()
    assert time.perf_counter() - start < 20
    assert found.status is Status.PLAN and found.cost == 11  # A*'s plan: optimal, so 11 (rovers p03's optimum)
    assert proof.status is Status.NONE and proof.search == "astar(lmcut(), bound=11)"
    assert race.wins == {"astar": 2}


@pytest.mark.parametrize(("runner", "code"), NO_ANSWER)
def test_a_race_proves_by_symk_whatever_a_runner_ends_with_that_is_no_answer(tmp_path, rovers_p03, runner, code):
    stand_ins = {"greedy": _script(tmp_path, "nothing", "exit 12"), "astar": _script(tmp_path, "stopped", "exit 23")}
    stand_ins[runner] = _script(tmp_path, f"{runner}{code}", f"exit {code}")
    race = _race(**stand_ins)
    try:
        assert race.solve(rovers_p03.domain, rovers_p03.problem, 11).status is Status.NONE  # SymK's proof
        assert race.solve(rovers_p03.domain, rovers_p03.problem, 12).cost == 11
    finally:
        race.close()
    assert not race.wins


@pytest.mark.parametrize("code", [engines.EXIT_SEARCH_UNSOLVABLE, engines.EXIT_SEARCH_UNSOLVABLE_WITHIN_BOUND])
def test_fast_downwards_astar_exhausted_is_a_proof(tmp_path, rovers_p03, code):
    race = _race(symk=_script(tmp_path, "slow", SLOW), greedy=_script(tmp_path, "gslow", SLOW),
                 astar=_script(tmp_path, "done", f"exit {code}"))  # fmt: skip
    try:
        assert race.solve(rovers_p03.domain, rovers_p03.problem, 11).status is Status.NONE
    finally:
        race.close()
    assert race.wins == {"astar": 1}


@pytest.mark.parametrize("astar", [engines.EXIT_SEARCH_UNSOLVED_INCOMPLETE, engines.EXIT_SEARCH_OUT_OF_TIME])
def test_the_runners_stops_and_the_greedy_searchs_exhaustion_are_no_proof(tmp_path, rovers_p03, astar):
    race = _race(symk=_script(tmp_path, "slow", SLOW), greedy=_script(tmp_path, "done", "exit 12"),
                 astar=_script(tmp_path, "astar", f"exit {astar}"))  # fmt: skip
    start = time.perf_counter()
    try:
        result = race.solve(rovers_p03.domain, rovers_p03.problem, 11, Budget.within(0.5))
    finally:
        race.close()
    assert result.status is Status.TIME and result.detail.startswith("time limit of")
    assert time.perf_counter() - start < 20


def test_a_race_raises_on_an_unmapped_code_and_answers_bounded_calls_only(tmp_path, rovers_p03):
    race = _race(symk=_script(tmp_path, "slow", SLOW), greedy=_script(tmp_path, "odd", "exit 35"),
                 astar=_script(tmp_path, "astar", SLOW))  # fmt: skip
    try:
        with pytest.raises(PlannerError, match="exit code 35"):
            race.solve(rovers_p03.domain, rovers_p03.problem, 11)
        with pytest.raises(ValueError, match="bounded"):
            race.solve(rovers_p03.domain, rovers_p03.problem)
    finally:
        race.close()



def test_a_race_expecting_a_proof_starts_its_runners_only_after_symks_first_cpu(tmp_path, rovers_p03):
    """With `expect_proof`, SymK runs alone until it has used PROOF_RUNNERS_AFTER of CPU: a quick proof never
    starts the runners; a SymK that does not answer gets them after that, and their plan wins."""
    marker = tmp_path / "started"
    race = _race(greedy=_script(tmp_path, "g", f"touch {marker}\nexit 12"),
                 astar=_script(tmp_path, "a", f"touch {marker}\nexit 23"))  # fmt: skip
    race.expect_proof = True
    try:
        assert race.solve(rovers_p03.domain, rovers_p03.problem, 11).status is Status.NONE  # SymK's own proof
        assert not marker.exists()
    finally:
        race.close()
    busy = _script(tmp_path, "busy", "while :; do :; done")  # SymK's stand-in burns CPU and never answers
    race = _race(symk=busy, astar=_script(tmp_path, "astar", SLOW))
    race.expect_proof = True
    try:
        result = race.solve(rovers_p03.domain, rovers_p03.problem, 14, Budget.within(60))
    finally:
        race.close()
    assert result.status is Status.PLAN and race.wins == {"greedy": 1}


def test_the_portfolio_expects_a_proof_where_the_questions_last_hand_over_was_one(rovers_p03, monkeypatch):
    auto = AutoPlanner()
    seen: list[bool] = []
    race = auto.refuter._engine
    solve = race.solve

    def spy(*args, **kwargs):
        seen.append(race.expect_proof)
        return solve(*args, **kwargs)

    monkeypatch.setattr(race, "solve", spy)
    try:
        assert auto.hand_over(rovers_p03, 11, key="q").status is Status.NONE
        assert auto.hand_over(rovers_p03, 11, key="q").status is Status.NONE
        assert auto.hand_over(rovers_p03, 12, key="q").status is Status.PLAN  # the same key, now refuted
        assert auto.hand_over(rovers_p03, 11, key="q").status is Status.NONE
        assert auto.hand_over(rovers_p03, 11).status is Status.NONE  # no key: nothing expected
    finally:
        auto.close()
    assert seen == [False, True, True, False, False] and not race.expect_proof

def test_the_portfolio_races_only_c3s_bounded_question():
    auto = AutoPlanner()
    assert isinstance(auto.refuter._engine, engines.Race) and isinstance(auto.engine._engine, engines.SymK)
    assert not isinstance(auto.engine._engine, engines.Race)  # solve() answers optimally: SymK alone
    auto.close()


def test_an_engine_translates_each_task_once_across_bounds(rovers_p03):
    fd = engines.FastDownward()
    try:
        assert fd.solve(rovers_p03.domain, rovers_p03.problem, 11).status is Status.NONE
        assert fd.solve(rovers_p03.domain, rovers_p03.problem, 12).cost == 11
        assert fd.translations == 1
        other = rovers_p03.problem.with_init(rovers_p03.problem.init - {next(iter(rovers_p03.problem.init))})
        fd.solve(rovers_p03.domain, other, 12)
        assert fd.translations == 2 and fd.calls == 3
    finally:
        fd.close()


def test_the_runners_start_at_symks_priority_and_drop_below_it_after_their_first_cpu(tmp_path, rovers_p03):
    import os

    def nice(name: str, when: str) -> Path:
        return tmp_path / f"{name}.{when}"

    # each runner: its priority at start, then after 0.2 s of its own CPU (a shell busy loop reading its /proc stat)
    runner = ("read -r s < /proc/$$/stat; set -- $s; echo ${{19}} > {start}\n"
              "while :; do read -r s < /proc/$$/stat; set -- $s; [ $(( ${{14}} + ${{15}} )) -ge 20 ] && break; done\n"
              "echo ${{19}} > {later}\nexit 12")  # fmt: skip
    # SymK proves once both runners have written both (at most 20 s)
    wait = " ".join(f"[ -e {nice(name, 'later')} ] &&" for name in ("greedy", "astar"))
    symk = f"i=0; while [ $i -lt 2000 ]; do {wait} exit 12; sleep 0.01; i=$((i + 1)); done; exit 12"
    race = _race(_script(tmp_path, "symk", symk), **{
        name: _script(tmp_path, name, runner.format(start=nice(name, "start"), later=nice(name, "later")))
        for name in ("greedy", "astar")})  # fmt: skip
    try:
        assert race.solve(rovers_p03.domain, rovers_p03.problem, 11).status is Status.NONE
    finally:
        race.close()
    assert engines.RUNNER_EAGER_SECONDS < 0.2 < min(r.cpu_seconds for r in engines.RUNNERS)
    for name in ("greedy", "astar"):
        assert int(nice(name, "start").read_text()) == os.nice(0)
        assert int(nice(name, "later").read_text()) == min(19, os.nice(0) + engines.RUNNER_NICE)


