"""The benchmark harness: one configuration end to end, resuming after kill -9, the report."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from concretize.evaluation.configs import Configuration
from concretize.evaluation.report import write_report
from concretize.evaluation.results import append_record, load_results, read_results
from concretize.evaluation.runner import pairs_to_run, run_pair
from concretize.evaluation.suites import Suite
from concretize.learning.modelspace import ModelSpace

from helpers import fixture_records, process_state, single_edits

FIXTURES = Path(__file__).resolve().parent / "fixtures"
TINY = Configuration("tiny-box", "packing", ("box_open",), seed=1, traces=2, tests=2, max_arity=2,
                     max_changes=3, trace_kinds=("fragile",))  # fmt: skip
SUITE = Suite("test", ("tiny-box",), time_limit=60, plan_time_limit=20, fig2=True)


@pytest.fixture(scope="module")
def records():
    return {m: run_pair(TINY, m, SUITE) for m in ("bf", "ss", "os")}


@pytest.mark.slow
def test_every_field_of_the_runners_records_is_in_the_schema(records):
    from concretize.evaluation.records import unknown_fields
    from concretize.evaluation.results import record_problem
    from concretize.evaluation.runner import lost_record

    for r in (*records.values(), lost_record("tiny-box", "ss", SUITE, "v", "lost")):
        assert unknown_fields(r) == [] and record_problem(r) is None, r["method"]
    assert unknown_fields({**records["ss"], "colour": "red"}) == ["colour"]


@pytest.mark.slow
def test_a_configuration_end_to_end(records):
    bf, ss, os_ = records["bf"], records["ss"], records["os"]
    for r in (bf, ss, os_):
        assert r["status"] == "ok"
        assert r["traces"] == 2 and r["tests"] == 2
        assert r["default_success"] == 0  # test problems are chosen so that the default plan fails
    # One candidate: open_box adds a fact that place needs. It is not M* itself (M* also
    # gives stack that precondition, which no trace shows), so the true model is not found.
    assert bf["candidates"] == ss["candidates"] == os_["candidates"] == 1
    assert not ss["true_model_found"]
    for r in (bf, ss, os_):  # a sub-model of M*: compare (learning/compare.py) says so
        assert r["sub_model_found"]
    # BF tests every model of cost <= 2 (the candidate's cost): count them independently.
    space = ModelSpace(TINY.incomplete, TINY.max_arity)
    level, total = {()}, 1
    for _ in range(2):
        level = set().union(*(single_edits(space, k, TINY.max_arity, 1) for k in level))
        total += len(level)
    assert bf["models_searched"] == total
    assert ss["models_searched"] < bf["models_searched"]
    # Robust plans from SS and OS succeed in M* on both test problems, at the optimal cost.
    for r in (ss, os_):
        assert r["plan_success"] == 2
        assert r["avg_cost_increase"] == 0
        assert [t["robust_success"] for t in r["per_test"]] == [True, True]
        assert r["partial_plans"] == r["safe_partial_plans"] == 0  # neither search was stopped by its 20 s
        assert [(t["plan_complete"], t["safe_plan_complete"]) for t in r["per_test"]] == [(True, True)] * 2
    assert ss["candidates_by_traces"] == [1, 1]
    assert os_["candidates_by_traces"] == [1, 1]
    assert "plan_success" not in bf  # BF records carry only the default plans


@pytest.mark.slow
def test_the_suites_planner_makes_the_traces_learns_and_judges(records, monkeypatch):
    """`bench --planner fd`: Fast Downward answers the pair's teacher, C3, default-plan and optimum calls."""
    from dataclasses import replace

    import concretize.planning.backends as backends

    made = []

    def counted(name):
        made.append(backends.FastDownwardPlanner())
        return made[-1]

    monkeypatch.setattr(backends, "make_planner", counted)
    r = run_pair(TINY, "ss", replace(SUITE, planner="fd", fig2=False))
    assert r["status"] == "ok" and r["settings"]["planner"] == "fd"
    assert made and made[0].calls >= 2 + 2 * 3  # two teacher plans; per test a default plan and two optima in M*
    ss = records["ss"]
    assert (r["candidates"], r["plan_success"], r["default_success"]) == (1, 2, 0) == (
        ss["candidates"], ss["plan_success"], ss["default_success"])  # fmt: skip


@pytest.mark.slow
def test_the_papers_online_search_dead_ends_where_ours_restarts(tmp_path):
    """Gold-miner without holds-laser: the paper's OS keeps the one candidate of traces 1-2, which no
    edit within max_changes = 4 repairs for trace 3, so it ends with none (a result, not an error);
    ours restarts that iteration from M~ with traces 1-3 and ends with SS's candidates."""
    suite = Suite("test", ("miner-laser",), time_limit=60, plan_time_limit=10, max_tests=2, fig2=False)
    paper, ours, ss = (run_pair("miner-laser", m, suite) for m in ("os-paper", "os", "ss"))
    assert paper["status"] == ours["status"] == "ok"
    assert paper["candidates"] == 0 and paper["candidates_by_traces"] == [1, 1, 0]
    assert paper["models_searched"] > 0 and paper["os_restarts"] == 0
    assert paper["tests"] == 2 and paper["plan_success"] == 0 and paper["avg_cost_increase"] is None
    assert ours["os_restarts"] == 1 and ours["candidates_by_traces"][:3] == [1, 1, ss["candidates"]]
    assert ours["candidates"] == ss["candidates"] == 2
    assert ours["plan_success"] == ss["plan_success"] == 2
    for r in (paper, ours):
        append_record(tmp_path / "r.jsonl", r)
    write_report(tmp_path / "r.jsonl", tmp_path / "report")
    md = (tmp_path / "report" / "table1.md").read_text()
    assert "| Miner: holds-laser | 4 | - | - | " + str(ours["models_searched"]) + " | - | - | 2 |" in md
    assert "OS (paper) finished without any candidate model in miner-laser" in md
    assert "OS (paper) robust plans succeed in M* on 0 of 2 held-out problems where the default plan fails" in md
    assert "OS restarted from M~ with every trace so far (iterations) in miner-laser (1)" in md
    online = f"| Miner: holds-laser | 4 | {ours['models_searched']} | {paper['models_searched']} | 2 | 0 |"
    assert online in md


@pytest.mark.slow
def test_a_killed_run_resumes_and_writes_each_record_once(tmp_path):
    results = tmp_path / "results.jsonl"
    cmd = [sys.executable, "-m", "concretize.cli", "bench", "--suite", "quick", "--only", "packing-box",
           "miner-gold", "--workers", "1", "--results", str(results)]  # fmt: skip
    env = {**os.environ, "PYTHONHASHSEED": "0"}
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env, start_new_session=True)
    deadline = time.time() + 120
    while time.time() < deadline and len(read_results(results)) < 1:
        time.sleep(0.1)
    proc.send_signal(signal.SIGKILL)  # the runner only: its workers must not outlive it
    proc.wait()
    assert _living_in_session(proc.pid) == [], "a worker outlived the killed runner"
    first = read_results(results)
    assert 1 <= len(first) < 6, "the kill should land while pairs are still left"
    done = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=300)
    assert done.returncode == 0, done.stderr
    final = read_results(results)
    keys = [(r["config"], r["method"]) for r in final]
    assert len(keys) == len(set(keys)) == 6  # 2 configurations x 3 methods, none twice
    assert final[: len(first)] == first  # what was written before the kill stays as it was


def _living_in_session(sid: int, wait: float = 5.0) -> list[int]:
    """Processes of session `sid` still alive (not zombies) after up to `wait` seconds; they are killed."""
    deadline = time.time() + wait
    while True:
        listed = subprocess.run(["pgrep", "-s", str(sid)], capture_output=True, text=True).stdout
        pids = [int(p) for p in listed.split()]
        alive = [p for p in pids if process_state(p) not in ("Z", "X", None)]
        if not alive or time.time() > deadline:
            break
        time.sleep(0.1)
    for pid in alive:
        os.kill(pid, signal.SIGKILL)
    return alive


@pytest.mark.slow
def test_bench_runs_only_the_methods_asked_for(tmp_path, capsys):
    from concretize.cli import main

    results = tmp_path / "r.jsonl"
    argv = ["bench", "--suite", "quick", "--only", "packing-box", "--methods", "os", "--results", str(results)]
    assert main(argv) == 0
    assert [(r["config"], r["method"]) for r in read_results(results)] == [("packing-box", "os")]
    assert "1 record(s) written" in capsys.readouterr().out


def test_a_line_cut_short_by_a_kill_is_ignored_and_the_next_record_gets_its_own_line(tmp_path):
    """The issue's case: the next record was appended onto the torn line and silently lost."""
    results = tmp_path / "r.jsonl"
    first, second, third = fixture_records()
    append_record(results, first)
    with results.open("a") as f:
        f.write('{"config": "b", "method": "ss", "sta')  # the write a kill interrupted
    found = load_results(results)
    assert found.records == [first]
    assert found.problems == [f"{results}:2: a record cut short (a write that was interrupted); ignored"]
    append_record(results, second)  # as the runner does: the torn end is removed first
    append_record(results, third)
    assert read_results(results) == [first, second, third]
    assert results.read_text().count("\n") == 3


def test_a_record_appended_onto_a_torn_line_by_an_older_runner_is_repaired(tmp_path):
    results = tmp_path / "r.jsonl"
    first, second, _ = fixture_records()
    results.write_text(json.dumps(first) + "\n" + '{"config": "b", "meth' + json.dumps(second) + "\n")
    found = load_results(results)
    assert found.records == [first, second]
    assert found.problems == [f"{results}:2: a record cut short by a crash, then a complete one: that one is read"]


@pytest.mark.parametrize(
    ("damage", "message"),
    [
        (lambda r: r.pop("models_searched"), "the record (status 'ok') lacks models_searched; the record is rejected"),
        (lambda r: r.pop("status"), "'status' is missing or not one of ok, timeout, error"),
        (lambda r: r.update(learn_seconds="3.1"), "'learn_seconds' has the wrong type"),
        (lambda r: r.update(plan_success=None, tests=None), "'tests' has the wrong type"),
        (lambda r: r.pop("tests"), "it has plan figures but no 'tests'"),
    ],
)
def test_a_record_lacking_result_fields_is_rejected_and_its_pair_runs_again(tmp_path, damage, message):
    results = tmp_path / "r.jsonl"
    records = fixture_records()
    damage(records[1])
    results.write_text("".join(json.dumps(r) + "\n" for r in records))
    found = load_results(results)
    assert found.records == [records[0], records[2]]
    assert found.problems == [f"{results}:2: {message}"] or message in found.problems[0]
    # bench: the pair of the rejected record is not done, it runs again (not skipped as done)
    suite = Suite("test", ("rovers-cal",), time_limit=1, plan_time_limit=1, methods=("bf", "ss", "os"))
    assert pairs_to_run(suite, found.records) == [("rovers-cal", "ss")]


def test_report_leaves_a_rejected_record_out_with_a_warning(tmp_path, capsys):
    """The issue's KeyError: `report` on a record without its result fields."""
    from concretize.cli import main

    results = tmp_path / "r.jsonl"
    records = fixture_records()
    del records[1]["models_searched"]
    results.write_text("".join(json.dumps(r) + "\n" for r in records))
    out = tmp_path / "report"
    assert main(["report", str(results), "--out", str(out)]) == 0
    err = capsys.readouterr().err
    rejected = "the record (status 'ok') lacks models_searched; the record is rejected"
    assert err == f"concretize: warning: {results}:2: {rejected}\n"
    assert "2 records from `r.jsonl` (1 line(s) of it left out, see the warnings)" in (out / "table1.md").read_text()


def test_bench_refuses_a_file_that_is_not_a_results_file(tmp_path, capsys):
    from concretize.cli import main

    notes = tmp_path / "notes.txt"
    notes.write_text("my notes\n")
    argv = ["bench", "--suite", "quick", "--only", "packing-box", "--methods", "os", "--results", str(notes)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err == (
        f"concretize: error: {notes}: is not a results file of `concretize bench` (line 1 is not a record); "
        "choose another --results\n"
    )
    assert notes.read_text() == "my notes\n"


@pytest.mark.parametrize("where", ["directory", "parent is a file"])
def test_bench_checks_the_results_file_before_any_pair_runs(tmp_path, capsys, where):
    from concretize.cli import main

    results = tmp_path / "dir.jsonl" if where == "directory" else tmp_path / "file" / "r.jsonl"
    (tmp_path / "dir.jsonl").mkdir()
    (tmp_path / "file").write_text("x")
    assert main(["bench", "--suite", "quick", "--only", "packing-box", "--results", str(results)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"concretize: error: {results}: ") and len(err.splitlines()) == 1  # no progress: no pair ran


@pytest.mark.slow
def test_report_renders_table1_and_fig2_from_a_fixture(tmp_path):
    paths = write_report(FIXTURES / "bench_results.jsonl", tmp_path)
    assert [p.name for p in paths] == ["table1.md", "table1.csv", "online.csv", "safe.csv", "fig2.png", "fig2.svg"]
    md = (tmp_path / "table1.md").read_text()
    # Our row: BF timed out (dashes), SS and OS finished; the paper's rows follow it.
    row = "| Rovers: calibrated | 3 | - | 412 | 388 | - | 2 | 2 | - | 3.10 | 2.50 | 8/8 | 8/8 | 0/8 | +0.25 | +0.38 |"
    assert row + " = | = |" in md  # M* SS, M* OS: the fixture's true model is a candidate
    assert "| *Rovers (paper)* | 3 | 1500 | 400 | 400 | 2 | 2 | 2 | 205.78 | 23.32 | 37.80 |" in md
    assert "**Two predicates missing at a time**" in md
    rescued = "SS robust plans succeed in M* on 8 of 8 held-out problems where the default plan fails"
    assert rescued + " (100%; Rovers 8/8)." in md
    assert "- BF stopped at the time limit in 1 configuration; the models it had judged" in md
    assert "of the canonical models within the bounds: rovers-cal 90,000 of 8,993,198." in md
    csv_text = (tmp_path / "table1.csv").read_text()
    assert csv_text.splitlines()[0].startswith("source,config,removed,Doms,#T")
    assert (tmp_path / "fig2.png").stat().st_size > 1000
    assert "<svg" in (tmp_path / "fig2.svg").read_text()[:500]


def test_report_of_an_empty_file_is_a_clear_error(tmp_path, capsys):
    from concretize.cli import main

    (tmp_path / "empty.jsonl").write_text("")
    assert main(["report", str(tmp_path / "empty.jsonl"), "--out", str(tmp_path / "out")]) == 2
    assert "no complete records" in capsys.readouterr().err




def test_the_fixture_file_matches_its_description():
    assert read_results(FIXTURES / "bench_results.jsonl") == fixture_records()


if __name__ == "__main__":  # regenerate the fixture: python tests/test_bench.py
    FIXTURES.mkdir(exist_ok=True)
    (FIXTURES / "bench_results.jsonl").write_text("".join(json.dumps(r) + "\n" for r in fixture_records()))


def test_table1_says_whether_the_true_model_or_a_sub_model_of_it_is_a_candidate():
    from concretize.evaluation.report import summary, table1

    records = fixture_records()
    for r in records:
        r["true_model_found"] = False
    records[1]["sub_model_found"] = True  # ss
    records[2]["sub_model_found"] = False  # os
    rows = table1(records)[1]
    assert rows[0][-2:] == ["M* SS", "M* OS"]
    [ours] = [r for r in rows if r[0] == "ours"]
    assert ours[-2:] == ["<", "no"]
    assert (
        "- SS: a sub-model of the true model (some of M*'s edits, no others) but not M* is a candidate in 1 "
        "configurations (rovers-cal); `concretize compare` shows which edits the traces did not need."
    ) in summary(records)
    del records[1]["sub_model_found"]  # a record from before the field: unknown, a dash
    [ours] = [r for r in table1(records)[1] if r[0] == "ours"]
    assert ours[-2:] == ["-", "no"]
