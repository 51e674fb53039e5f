"""SIGTERM (what `timeout`, schedulers and `kill` send) and SIGHUP behave like Ctrl-C: the search
stops, the partial result is written and marked partial, and the exit code is 128 + the signal.

Each test runs the command line in a real process and signals it mid-search.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from concretize.learning.candidates import read_candidates

pytestmark = pytest.mark.slow  # real searches, signalled after seconds

ENV = {**os.environ, "PYTHONHASHSEED": "0"}
PACKING_4X3 = """(define (problem packing-4x3) (:domain packing)
  (:objects vase glass book cup - item box1 box2 box3 - box)
  (:init (handempty) (on_shelf vase) (on_shelf glass) (on_shelf book) (on_shelf cup)
         (box_empty box1) (box_empty box2) (box_empty box3))
  (:goal (and (item_packed vase) (item_packed glass) (item_packed book) (item_packed cup))))
"""


@pytest.fixture(scope="module")
def slow(tmp_path_factory):
    """A BF search on Rovers (minutes) and a robust search on packing with 4 items (a minute or more)."""
    from concretize.cli import main
    from concretize.data import data_path
    from concretize.evaluation.configs import configuration, instances
    from concretize.planning.backends import BuiltinPlanner
    from concretize.traces.teacher import teacher_traces, write_trace_dir

    d = tmp_path_factory.mktemp("slow")
    config = configuration("rovers-cal")
    problems = instances(config, BuiltinPlanner()).traces[:2]
    incomplete, traces = teacher_traces(config.complete, frozenset(config.removed), problems, BuiltinPlanner())
    write_trace_dir(d / "rovers", incomplete, traces)
    packing = [str(data_path("packing", f"{n}.pddl")) for n in ("paper", "train2")]
    domain = str(data_path("packing", "domain.pddl"))
    assert main(["traces", "--domain", domain, "--remove", "not_fragile", *packing, "--out", str(d / "traces")]) == 0
    assert main(["learn", "--traces", str(d / "traces"), "--init-facts", "1", "--out", str(d / "cand")]) == 0
    (d / "p4x3.pddl").write_text(PACKING_4X3)
    return d


def signalled(argv: list, lock: Path, sig: int, after: float = 1.5) -> subprocess.CompletedProcess:
    """Run the command line; once its output is locked (the work has started), wait `after` s and send `sig`."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "concretize.cli", *map(str, argv)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV,
    )  # fmt: skip
    deadline = time.time() + 120
    while not lock.exists() and proc.poll() is None and time.time() < deadline:
        time.sleep(0.02)
    time.sleep(after)
    assert proc.poll() is None, "the command ended before the signal: " + proc.stderr.read()
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=120)
    return subprocess.CompletedProcess(argv, proc.returncode, out, err)


@pytest.mark.parametrize(("sig", "code", "reason"), [(signal.SIGTERM, 143, "interrupted by SIGTERM"),
                                                     (signal.SIGHUP, 129, "interrupted by SIGHUP"),
                                                     (signal.SIGINT, 130, "interrupted")])  # fmt: skip
def test_learn_writes_its_partial_result_on_a_signal(slow, tmp_path, sig, code, reason):
    out = tmp_path / "cand"
    argv = ["learn", "--traces", slow / "rovers", "--method", "bf", "--out", out]
    run = signalled(argv, tmp_path / ".cand.lock", sig)
    assert run.returncode == code, run.stderr
    assert "Traceback" not in run.stderr
    assert f"complete          no: {reason} (candidates not proven minimal)" in run.stdout
    stats = json.loads((out / "manifest.json").read_text())["stats"]
    assert stats["complete"] is False and stats["interrupted"] is True and stats["stop_reason"] == reason
    assert stats["models_searched"] > 0
    cs = read_candidates(out)  # complete and consistent
    assert not cs.complete


def test_plan_writes_the_best_plan_so_far_on_sigterm(slow, tmp_path):
    plan = tmp_path / "robust.plan"
    argv = ["plan", "--candidates", slow / "cand", "--problem", slow / "p4x3.pddl", "--out", plan]
    run = signalled(argv, tmp_path / ".robust.plan.lock", signal.SIGTERM, after=2.0)
    assert run.returncode == 143, run.stderr
    assert "search interrupted by SIGTERM, not proven optimal" in run.stdout
    report = json.loads((tmp_path / "robust.plan.json").read_text())
    assert report["complete"] is False and report["stop_reason"] == "interrupted by SIGTERM"
    assert 0 <= report["probability"] <= report["upper_bound"] <= 1
    assert report["default"] is None  # not computed after the signal
    assert plan.read_text().count("\n") == len(report["plan"]) + 1  # the plan and its cost line


def test_run_stops_after_an_interrupted_learning_and_keeps_the_candidates(slow, tmp_path):
    argv = ["run", "--traces", slow / "rovers", "--method", "bf", "--problem", slow / "rovers" / "t01.pddl",
            "--candidates-out", tmp_path / "cand", "--out", tmp_path / "x.plan"]  # fmt: skip
    run = signalled(argv, tmp_path / ".cand.lock", signal.SIGTERM)
    assert run.returncode == 143, run.stderr
    assert "learning interrupted after" in run.stdout and "no plan made" in run.stdout
    assert not (tmp_path / "x.plan").exists()
    assert not read_candidates(tmp_path / "cand").complete


def test_bench_stops_at_once_on_sigterm_and_leaves_no_worker(tmp_path):
    results = tmp_path / "r.jsonl"
    argv = ["bench", "--suite", "paper", "--only", "rovers-cal", "--methods", "bf", "--time-limit", "300",
            "--results", results]  # fmt: skip
    proc = subprocess.Popen(
        [sys.executable, "-m", "concretize.cli", *map(str, argv)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV, start_new_session=True,
    )  # fmt: skip
    time.sleep(3)
    proc.send_signal(signal.SIGTERM)
    proc.communicate(timeout=60)  # the pair in flight (up to 300 s) is not waited for
    assert proc.returncode == 143
    listed = subprocess.run(["pgrep", "-s", str(proc.pid)], capture_output=True, text=True).stdout.split()
    assert listed == [], "a worker outlived the runner"
    assert not (tmp_path / ".r.jsonl.lock").exists()
