"""Sweeps beyond one machine: Ray tasks, shards of a suite, and reports merged from several files.

The runs use two configurations of the quick suite with its budgets (BF, SS and OS of
each: the quick suite's shape, in a third of its time). Their records do not depend on
speed: no learning run nears its limit and every robust plan is proven optimal
(packing-fragile, the quick suite's fourth configuration, is left out because its robust
plans stop at their 10 s limit, so their figures depend on the machine's load). Records
of the same pair are compared without the fields that measure the run (`MEASURED`).

The Ray tests need the `ray` extra (`pip install 'concretize[ray]'`, which `make test`
installs); without it they are skipped, unless CONCRETIZE_REQUIRE_RAY is set (CI sets it),
when a missing Ray fails them. Every Ray instance a test starts is shut down by it.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import pytest

from concretize.cli import main
from concretize.errors import InputError
from concretize.evaluation.executors import LocalExecutor, RayExecutor
from concretize.evaluation.results import append_record, merge_results, read_results
from concretize.evaluation.runner import run_suite
from concretize.evaluation.suites import Shard, parse_shard, suite

from helpers import process_state

ONLY = ("miner-gold", "packing-box")
SMALL = replace(suite("quick"), configurations=ONLY)
PAIRS = {(c, m) for c in ONLY for m in ("bf", "ss", "os")}
MEASURED = {"seconds", "learn_seconds", "phases", "peak_memory_mib", "host"}
ENV = {k: v for k, v in os.environ.items() if k != "RAY_ADDRESS"}
BENCH = [sys.executable, "-m", "concretize.cli", "bench", "--suite", "quick", "--only", *ONLY]


def ray_or_skip():
    if os.environ.get("CONCRETIZE_REQUIRE_RAY"):
        import ray  # CI: a missing Ray is a failure, not a skip

        return ray
    return pytest.importorskip("ray", reason="Ray is not installed (pip install 'concretize[ray]'; make test has it)")


def unmeasured(records: list[dict]) -> dict[tuple[str, str], dict]:
    """Records by pair, without the fields that measure the run (times, memory, host)."""
    return {(r["config"], r["method"]): {k: v for k, v in r.items() if k not in MEASURED} for r in records}


@pytest.fixture(scope="module")
def local_run(tmp_path_factory) -> list[dict]:
    """The small suite run by the local executor with two workers: the reference of every comparison."""
    results = tmp_path_factory.mktemp("local") / "local.jsonl"
    written = run_suite(SMALL, results, workers=2)
    assert {(r["config"], r["method"]) for r in written} == PAIRS
    assert all(r["status"] == "ok" for r in written), [r.get("error") for r in written]
    assert read_results(results) == written
    return written


# --- Ray ------------------------------------------------------------------------------------------


@pytest.fixture(scope="class")
def ray():
    """A local Ray instance started here with 2 CPUs (`ray.init`), as a user's script would; shut down after the
    class that uses it (before the tests that start Ray instances of their own)."""
    ray = ray_or_skip()
    previous = signal.getsignal(signal.SIGTERM)
    ray.init(num_cpus=2, include_dashboard=False, logging_level="warning", object_store_memory=100 * 2**20)
    signal.signal(signal.SIGTERM, previous)  # ray.init replaced it
    yield ray
    ray.shutdown()


class TestRayInThisProcess:
    """The runner on a Ray instance this process started: it uses it and leaves it running."""

    @pytest.mark.slow
    def test_ray_gives_the_records_of_the_local_executor(self, ray, local_run, tmp_path):
        results = tmp_path / "ray.jsonl"
        executor = RayExecutor()
        written = run_suite(SMALL, results, executor=executor)
        assert not executor.started  # it used this process's instance and left it running for us
        assert read_results(results) == written  # the driver wrote every record, each once
        assert unmeasured(written) == unmeasured(local_run)
        assert all(r["host"] and r["seconds"] > 0 for r in written)

    @pytest.mark.slow
    def test_a_lost_task_is_an_error_record_and_runs_again(self, ray, local_run, tmp_path):
        results = tmp_path / "lost.jsonl"
        one = replace(SMALL, configurations=("packing-box",), methods=("os",))
        with KillFirst("ray::_task"):  # the worker running the task, killed as if by the OOM killer
            [lost] = run_suite(one, results, executor=RayExecutor())
        assert lost["status"] == "error" and lost["error"].startswith("lost by Ray: WorkerCrashedError"), lost
        [again] = run_suite(one, results, executor=RayExecutor())  # the error is not done: it runs again
        assert read_results(results) == [lost, again]
        assert unmeasured([again]) == {k: v for k, v in unmeasured(local_run).items() if k == ("packing-box", "os")}

    @pytest.mark.slow
    def test_the_memory_budget_holds_in_a_ray_task(self, ray, tmp_path):
        stop = memory_limited(tmp_path, RayExecutor(memory_mib=MEMORY_LIMIT))  # Ray also books the memory
        assert stop == f"memory limit of {MEMORY_LIMIT} MiB reached"


@pytest.mark.slow
def test_a_killed_ray_driver_resumes_without_losing_or_repeating_a_pair(local_run, tmp_path):
    """The CLI's own local Ray instance (no --address): kill -9 the driver mid-run, then run the command again."""
    ray_or_skip()
    results = tmp_path / "results.jsonl"
    cmd = [*BENCH, "--executor", "ray", "--workers", "2", "--results", str(results)]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=ENV, start_new_session=True)
    try:
        deadline = time.time() + 180
        while time.time() < deadline and len(read_results(results)) < 1 and proc.poll() is None:
            time.sleep(0.05)
        proc.send_signal(signal.SIGKILL)  # the driver only: Ray's processes must go with it
        proc.wait()
        first = read_results(results)
        assert 1 <= len(first) < len(PAIRS), "the kill should land while pairs are still left"
        # The driver's local instance goes with it: its GCS and raylet at once, the workers that ran the pairs
        # in flight at once too (nothing runs a pair for a results file no one writes). Ray's two agents and
        # any worker it was starting exit by themselves when they notice, idle, within about a minute (seen
        # by hand: 20-70 s); the test does not wait for them, it ends them.
        assert living(proc.pid, wait=10, only=("ray::",), spare=AGENTS) == [], "a Ray worker outlived the driver"
        done = subprocess.run(cmd, capture_output=True, text=True, env=ENV, timeout=300)
        assert done.returncode == 0, done.stderr
        assert "running on a local Ray instance: 2 CPU(s) on 1 node(s)" in done.stderr
    finally:
        living(proc.pid, wait=0)  # Ray's idle agents and starting workers of the killed instance, if still there
    final = read_results(results)
    keys = [(r["config"], r["method"]) for r in final]
    assert len(keys) == len(set(keys)) == len(PAIRS)  # every pair once: none lost, none twice
    assert final[: len(first)] == first  # what was written before the kill stays as it was
    assert unmeasured(final) == unmeasured(local_run)


def test_without_ray_the_ray_executor_is_a_clear_error(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray fails, as where it is not installed
    argv = ["bench", "--only", "packing-box", "--executor", "ray", "--results", str(tmp_path / "r.jsonl")]
    assert main(argv) == 2
    assert capsys.readouterr().err == (
        "concretize: error: --executor ray needs Ray, which is not installed: pip install 'concretize[ray]'\n"
    )
    assert not (tmp_path / "r.jsonl").exists()


def test_an_unreachable_cluster_is_a_clear_error_at_once(tmp_path, capsys):
    ray_or_skip()
    import socket

    with socket.socket() as closed:  # a port nothing listens on
        closed.bind(("127.0.0.1", 0))
        address = f"127.0.0.1:{closed.getsockname()[1]}"
    argv = ["bench", "--only", "packing-box", "--executor", "ray", "--address", address, "--results",
            str(tmp_path / "r.jsonl")]  # fmt: skip
    assert main(argv) == 2
    assert capsys.readouterr().err == (
        f"concretize: error: cannot reach the Ray cluster at {address}: Connection refused (is Ray running there?)\n"
    )


def test_address_without_the_ray_executor_is_a_clear_error(tmp_path, capsys):
    assert main(["bench", "--address", "auto", "--results", str(tmp_path / "r.jsonl")]) == 2
    assert capsys.readouterr().err == "concretize: error: --address names a Ray cluster: it needs --executor ray\n"


# --- the local executor's lost worker ------------------------------------------------------------


@pytest.mark.slow
def test_a_local_worker_killed_mid_pair_is_an_error_record_and_runs_again(local_run, tmp_path):
    results = tmp_path / "lost.jsonl"
    one = replace(SMALL, configurations=("packing-box",), methods=("os",))
    with KillFirst(command_line(os.getpid())):  # the forked worker: a copy of this process
        [lost] = run_suite(one, results, executor=LocalExecutor(1))
    assert lost["status"] == "error" and lost["error"] == "lost: its worker process died (killed, or out of memory)"
    [again] = run_suite(one, results, workers=1)
    assert unmeasured([again]) == {k: v for k, v in unmeasured(local_run).items() if k == ("packing-box", "os")}


@pytest.mark.slow
def test_the_memory_budget_holds_in_a_local_worker(tmp_path):
    assert memory_limited(tmp_path, LocalExecutor(1)) == f"memory limit of {MEMORY_LIMIT} MiB reached"


MEMORY_LIMIT = 20  # MiB: less than any Python process with the planner loaded holds


def memory_limited(tmp_path: Path, executor) -> str:
    """A pair under a memory budget no process can keep: its learning stops at once, a dash in Table 1."""
    one = replace(SMALL, configurations=("packing-box",), methods=("ss",), memory_limit=MEMORY_LIMIT)
    [record] = run_suite(one, tmp_path / "r.jsonl", executor=executor)
    assert record["status"] == "timeout" and record["models_searched"] == 0, record
    assert record["settings"]["memory_limit"] == MEMORY_LIMIT
    return record["stop_reason"]


# --- shards ---------------------------------------------------------------------------------------


@pytest.mark.slow
def test_three_shards_cover_the_suite_once_and_merge_into_the_unsharded_report(local_run, tmp_path, capsys):
    files = [tmp_path / f"shard-{i}.jsonl" for i in (1, 2, 3)]
    for i, path in enumerate(files, start=1):
        assert main([*BENCH[3:], "--shard", f"{i}/3", "--workers", "2", "--results", str(path)]) == 0
    shards = [read_results(f) for f in files]
    keys = [(r["config"], r["method"]) for records in shards for r in records]
    assert len(keys) == len(set(keys)) and set(keys) == PAIRS  # each pair in exactly one shard
    for i, records in enumerate(shards, start=1):  # the slices are the suite's pairs dealt out, as documented
        assert sorted((r["config"], r["method"]) for r in records) == sorted(SMALL.pairs()[i - 1 :: 3])
    assert unmeasured(merge_results(files).records) == unmeasured(local_run)
    # The report of the three files (merged) is the report of the unsharded run. The runs measured
    # different times, so both are drawn from copies without the measured fields.
    unsharded = tmp_path / "full.jsonl"
    for r in local_run:
        append_record(unsharded, without_measures(r))
    copies = []
    for path in files:
        copies.append(tmp_path / "copies" / path.name)
        for r in read_results(path):
            append_record(copies[-1], without_measures(r))
    capsys.readouterr()
    assert main(["report", str(tmp_path / "copies"), "--out", str(tmp_path / "merged")]) == 0
    assert main(["report", str(unsharded), "--out", str(tmp_path / "single")]) == 0
    merged_png, single_png = ((tmp_path / d / "fig2.png").read_bytes() for d in ("merged", "single"))
    assert merged_png == single_png  # (the SVG has a random salt in its ids)
    for name in ("table1.md", "table1.csv", "online.csv"):
        merged, single = ((tmp_path / d / name).read_text().splitlines() for d in ("merged", "single"))
        if name == "table1.md":  # the line naming the files read differs, and only it
            assert merged[2].startswith("6 records from 3 files (`shard-1.jsonl`, `shard-2.jsonl`, `shard-3.jsonl`)")
            assert single[2].startswith("6 records from `full.jsonl`")
            merged, single = merged[3:], single[3:]
        assert merged == single, name


def without_measures(record: dict) -> dict:
    return {**record, "seconds": 0, "learn_seconds": 0, "phases": {}, "peak_memory_mib": 0, "host": "h"}


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("2", "--shard must be I/N with whole numbers, e.g. 2/5 (the 2nd of 5 slices), got '2'"),
        ("a/3", "--shard must be I/N with whole numbers, e.g. 2/5 (the 2nd of 5 slices), got 'a/3'"),
        ("-1/3", "--shard must be I/N with whole numbers, e.g. 2/5 (the 2nd of 5 slices), got '-1/3'"),
        ("1/3/4", "--shard must be I/N with whole numbers, e.g. 2/5 (the 2nd of 5 slices), got '1/3/4'"),
        ("1.5/3", "--shard must be I/N with whole numbers, e.g. 2/5 (the 2nd of 5 slices), got '1.5/3'"),
        ("0/3", "--shard 0/3: the slice I must be between 1 and N = 3"),
        ("4/3", "--shard 4/3: the slice I must be between 1 and N = 3"),
        ("1/0", "--shard 1/0: the number of slices N must be at least 1"),
        ("1/13", "--shard 1/13: the suite has 12 pair(s) to share out, so 13 slices would leave some empty; "
                 "use at most 12"),
    ],
)  # fmt: skip
def test_a_bad_shard_is_a_clear_error_before_anything_runs(tmp_path, capsys, text, message):
    results = tmp_path / "r.jsonl"
    assert main(["bench", "--suite", "quick", f"--shard={text}", "--results", str(results)]) == 2
    assert capsys.readouterr().err == f"concretize: error: {message}\n"
    assert not results.exists()


def test_shards_deal_the_pairs_out_and_depend_on_nothing_else():
    quick = suite("quick")
    every = quick.pairs()
    assert every[:4] == [(c, "ss") for c in quick.configurations]  # SS and OS first, BF last
    assert every[-4:] == [(c, "bf") for c in quick.configurations]
    slices = [replace(quick, shard=Shard(i, 5)).pairs() for i in range(1, 6)]
    assert sorted(p for s in slices for p in s) == sorted(every)  # a partition of the suite
    assert [len(s) for s in slices] == [3, 3, 2, 2, 2]
    assert slices[1] == [every[1], every[6], every[11]]
    assert parse_shard("2/5") == Shard(2, 5) and str(Shard(2, 5)) == "2/5"


# --- merging results files -----------------------------------------------------------------------


def _record(config: str, method: str, **fields) -> dict:
    base = {"config": config, "method": method, "status": "ok", "domain": "packing", "n_removed": 1,
            "removed": ["box_open"], "traces": 2, "models_searched": 30, "candidates": 1, "learn_seconds": 0.5,
            "true_model_found": False}  # fmt: skip
    return {**base, **fields}


def _write(path: Path, *records: dict) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("".join(json.dumps(r) + "\n" for r in records))
    return path


def test_merging_counts_an_exact_copy_once_and_lets_a_rerun_replace_an_error(tmp_path):
    a, b = _record("packing-box", "ss"), _record("packing-box", "os")
    error = {"config": "packing-box", "method": "bf", "status": "error", "error": "lost by Ray: NodeDiedError: x"}
    bf = _record("packing-box", "bf", models_searched=718)
    one = _write(tmp_path / "d" / "1.jsonl", a, error)
    two = _write(tmp_path / "d" / "2.jsonl", b, bf, a)  # a again: an exact duplicate
    (tmp_path / "d" / ".1.jsonl.lock").write_text("")  # the runner's lock file is not a results file
    merged = merge_results([tmp_path / "d", one])  # the directory, and one of its files again
    assert merged.records == [a, bf, b]
    assert merged.where == [f"{one}:1", f"{two}:2", f"{two}:1"]
    assert merge_results([two, one]).records == [b, bf, a]  # a later error does not undo a finished pair


def test_merging_two_different_records_of_one_pair_is_a_clear_error(tmp_path, capsys):
    one = _write(tmp_path / "1.jsonl", _record("packing-box", "ss"))
    two = _write(tmp_path / "2.jsonl", _record("packing-box", "os"), _record("packing-box", "ss", learn_seconds=0.7))
    with pytest.raises(InputError) as caught:
        merge_results([one, two])
    message = (
        f"conflicting records of packing-box ss: {one}:1 and {two}:2 differ in learn_seconds "
        "(the pair ran twice; keep one of the two)"
    )
    assert str(caught.value) == message
    assert main(["report", str(one), str(two), "--out", str(tmp_path / "out")]) == 2
    assert capsys.readouterr().err == f"concretize: error: {message}\n"
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("what", ["missing", "empty directory"])
def test_report_names_a_missing_file_or_an_empty_directory(tmp_path, capsys, what):
    path = tmp_path / "nothing"
    if what == "empty directory":
        path.mkdir()
    assert main(["report", str(path), "--out", str(tmp_path / "out")]) == 2
    reason = "no such results file or directory" if what == "missing" else "a directory without results files (*.jsonl)"
    assert capsys.readouterr().err == f"concretize: error: {path}: {reason}\n"


# --- helpers --------------------------------------------------------------------------------------

AGENTS = ("ray::DashboardAgent", "ray::RuntimeEnvAgent", "ray::Dashboard", "ray::RuntimeEnv")


class KillFirst:
    """Within the block, SIGKILL the first descendant of this process whose command line starts with `prefix`
    (a worker running a pair), once, as soon as it appears."""

    def __init__(self, prefix: str) -> None:
        self.prefix = prefix
        self.killed: int | None = None

    def __enter__(self):
        import threading

        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._watch, daemon=True)
        self.thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self.stop.set()
        self.thread.join()
        assert self.killed is not None, f"no process '{self.prefix}...' appeared"

    def _watch(self) -> None:
        while not self.stop.is_set() and self.killed is None:
            for pid in descendants(os.getpid()):
                if command_line(pid).startswith(self.prefix):
                    time.sleep(0.05)  # inside its pair by then (a pair of the quick suite can end in 0.3 s)
                    try:
                        os.kill(pid, signal.SIGKILL)
                    except ProcessLookupError:  # it ended first: the assertion on exit says so
                        return
                    self.killed = pid
                    return
            time.sleep(0.02)


def descendants(root: int) -> list[int]:
    children: dict[int, list[int]] = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                ppid = int((entry / "stat").read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
            children.setdefault(ppid, []).append(int(entry.name))
    found, todo = [], [root]
    while todo:
        for child in children.get(todo.pop(), []):
            found.append(child)
            todo.append(child)
    return found


def command_line(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
    except OSError:
        return ""


def living(sid: int, wait: float, only: tuple[str, ...] = ("",), spare: tuple[str, ...] = ()) -> list[int]:
    """Processes of session `sid` alive (not zombies) after up to `wait` seconds whose command line starts with
    one of `only` and none of `spare`; the ones returned are killed (never leave a Ray process running)."""
    deadline = time.time() + wait
    while True:
        listed = subprocess.run(["pgrep", "-s", str(sid)], capture_output=True, text=True).stdout
        alive = [p for p in map(int, listed.split()) if process_state(p) not in ("Z", "X", None)]
        alive = [p for p in alive if command_line(p).startswith(only) and not command_line(p).startswith(spare)]
        if not alive or time.time() > deadline:
            break
        time.sleep(0.2)
    for pid in alive:
        os.kill(pid, signal.SIGKILL)
    return alive


def _terminate_self() -> None:
    os.kill(os.getpid(), signal.SIGTERM)
    time.sleep(30)


def test_a_local_worker_ends_quietly_on_sigterm(capfd):
    """SIGTERM to a worker (the runner's cancel, or to the whole process group) ends it without a traceback."""
    from concurrent.futures.process import BrokenProcessPool

    from concretize.cli.signals import stop_on_signals

    with stop_on_signals(), LocalExecutor(1) as executor:  # the handlers `concretize bench` runs under
        future = executor.submit(_terminate_self)
        with pytest.raises(BrokenProcessPool):
            future.result(timeout=60)
        assert executor.lost(future.exception()) == "lost: its worker process died (killed, or out of memory)"
    assert "Traceback" not in capfd.readouterr().err
