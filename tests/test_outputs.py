"""Outputs are written whole, never over what concretize did not write, one writer at a time.

The kill and concurrency cases kill and race real processes: a writer armed by
CONCRETIZE_TEST_KILL_AT=N SIGKILLs itself at the N-th step of its writes (every step is
tried), strace injects SIGKILL at a system call, and two `learn` runs race for one --out.
"""

from __future__ import annotations

import itertools
import json
import os
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from concretize import outputs
from concretize.cli import main
from concretize.errors import OutputError
from concretize.learning.candidates import read_candidates, write_candidates
from concretize.outputs import KILL_AT, MARKER, prepare_dir, prepare_file

BAD = Path(__file__).resolve().parent / "bad_inputs"
TINY = BAD / "traces" / "ok"  # one trace, learned in milliseconds
ENV = {**os.environ, "PYTHONHASHSEED": "0"}


def concretize(*argv: str, env: dict | None = None, **kw) -> subprocess.CompletedProcess:
    """The command line in a process of its own."""
    command = [sys.executable, "-m", "concretize.cli", *map(str, argv)]
    return subprocess.run(command, capture_output=True, text=True, timeout=300, env=env or ENV, **kw)


def one_error_line(run: subprocess.CompletedProcess, *fragments: str) -> str:
    """The run failed with exit 2 and one `concretize: error:` line holding every fragment."""
    assert run.returncode == 2, (run.returncode, run.stdout, run.stderr)
    lines = [line for line in run.stderr.splitlines() if not line.startswith("models ")]  # progress lines
    assert len(lines) == 1 and lines[0].startswith("concretize: error: "), run.stderr
    assert "Traceback" not in run.stderr
    for f in fragments:
        assert f in lines[0], lines[0]
    return lines[0]


def listing(directory: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(directory.iterdir())}


@pytest.fixture(scope="module")
def two_results(tmp_path_factory):
    """Two different candidate directories of the packing traces (5 and 2 candidates)."""
    d = tmp_path_factory.mktemp("results")
    from concretize.data import data_path

    domain = data_path("packing", "domain.pddl")
    problems = [data_path("packing", f"{n}.pddl") for n in ("paper", "train2")]
    assert main(["traces", "--domain", str(domain), "--remove", "not_fragile", *map(str, problems),
                 "--out", str(d / "traces")]) == 0  # fmt: skip
    assert main(["learn", "--traces", str(d / "traces"), "--init-facts", "1", "--out", str(d / "five")]) == 0
    assert main(["learn", "--traces", str(d / "traces"), "--max-changes", "3", "--out", str(d / "two")]) == 0
    assert len(read_candidates(d / "five").candidates) == 5
    assert len(read_candidates(d / "two").candidates) == 2
    return d


# --- files -----------------------------------------------------------------------------------


def test_a_file_is_replaced_whole_and_leaves_nothing_beside_it(tmp_path):
    target = tmp_path / "robust.plan"
    target.write_text("old\n")
    prepare_file(target).write("new\n")
    assert target.read_text() == "new\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["robust.plan"]  # no temporary file, no lock left


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda d: (d / "plan").mkdir(), "is a directory; expected the path of a file"),
        (lambda d: (d / "file").write_text("x"), "file is a file, not a directory"),
    ],
)
def test_a_file_output_that_cannot_be_a_file_is_refused(tmp_path, make, message):
    make(tmp_path)
    target = tmp_path / "plan" if "directory;" in message else tmp_path / "file" / "sub" / "x.plan"
    with pytest.raises(OutputError, match=message):
        prepare_file(target)


def test_a_device_is_written_directly_and_a_full_one_is_a_clear_error():
    with pytest.raises(OutputError, match="/dev/full: cannot write: No space left on device"):
        prepare_file("/dev/full").write("(a)\n")
    prepare_file("/dev/null").write("(a)\n")


def test_an_output_is_never_an_input(tmp_path):
    domain = tmp_path / "d.pddl"
    domain.write_text("x")
    with pytest.raises(OutputError, match="is an input of this command"):
        prepare_file(domain, [domain])
    (tmp_path / "in").mkdir()
    with pytest.raises(OutputError, match="lies inside the input directory"):
        prepare_file(tmp_path / "in" / "out.plan", [tmp_path / "in"])
    with pytest.raises(OutputError, match="contains the input"):
        prepare_dir(tmp_path, "learn", [domain])
    assert domain.read_text() == "x"


# --- directories: whose they are -------------------------------------------------------------


def test_a_directory_concretize_did_not_write_is_never_replaced(tmp_path, two_results):
    """The issue's case: a folder with candidate_handwritten.pddl and an unrelated manifest.json."""
    out = tmp_path / "mine"
    out.mkdir()
    (out / "candidate_handwritten.pddl").write_text("(define (domain mine))\n")
    (out / "manifest.json").write_text('{"my": "notes"}\n')
    before = listing(out)
    for force in ([], ["--force"]):
        run = concretize("learn", "--traces", two_results / "traces", "--init-facts", "1", "--out", out, *force)
        one_error_line(run, "is not empty and was not written by concretize", "choose another output directory")
        assert "models searched" not in run.stdout  # refused before the search
    assert listing(out) == before


def test_an_earlier_result_is_replaced_only_with_force(tmp_path, two_results):
    out = tmp_path / "cand"
    shutil.copytree(two_results / "two", out)
    run = concretize("learn", "--traces", two_results / "traces", "--init-facts", "1", "--out", out)
    one_error_line(run, "holds an earlier result of `concretize learn`; pass --force to replace it")
    assert len(read_candidates(out).candidates) == 2
    run = concretize("learn", "--traces", two_results / "traces", "--init-facts", "1", "--out", out, "--force")
    assert run.returncode == 0, run.stderr
    assert len(read_candidates(out).candidates) == 5


@pytest.mark.parametrize("change", ["edit", "extra file"])
def test_a_result_someone_changed_is_not_ours_any_more(tmp_path, two_results, change):
    out = tmp_path / "cand"
    shutil.copytree(two_results / "two", out)
    if change == "edit":
        (out / "candidate_01.pddl").write_text((out / "candidate_01.pddl").read_text() + "; my notes\n")
        expected = "its candidate_01.pddl changed since concretize wrote it"
    else:
        (out / "notes.txt").write_text("mine\n")
        expected = "holds notes.txt, which concretize did not write there"
    with pytest.raises(OutputError, match=expected):
        write_candidates(out, read_candidates(two_results / "five"), force=True)


def test_learn_refuses_to_write_into_its_own_trace_directory(tmp_path, two_results):
    traces = tmp_path / "traces"
    shutil.copytree(two_results / "traces", traces)
    before = listing(traces)
    for out, message in [
        (traces, "is an input of this command"),
        (traces / "cand", "lies inside the input directory"),
        (tmp_path, "contains the input"),
    ]:
        one_error_line(concretize("learn", "--traces", traces, "--out", out, "--force"), message)
    assert listing(traces) == before


def test_an_empty_directory_is_written(tmp_path, two_results):
    out = tmp_path / "empty"
    out.mkdir()
    write_candidates(out, read_candidates(two_results / "two"))
    assert (out / MARKER).exists() and len(read_candidates(out).candidates) == 2


# --- digests ---------------------------------------------------------------------------------


def test_a_candidate_file_that_does_not_match_the_manifest_is_a_clear_error(tmp_path, two_results):
    """The issue's case: the manifest describes one model, the file holds another."""
    out = tmp_path / "cand"
    shutil.copytree(two_results / "five", out)
    (out / "candidate_03.pddl").write_bytes((out / "candidate_05.pddl").read_bytes())
    problem = two_results / "traces" / "paper.pddl"
    run = concretize("plan", "--candidates", out, "--problem", problem, "--out", tmp_path / "x.plan")
    one_error_line(run, "candidate_03.pddl: does not match the digest in manifest.json")
    assert not (tmp_path / "x.plan").exists()


# --- kills -----------------------------------------------------------------------------------

WRITER = """
import sys
from concretize.learning.candidates import read_candidates, write_candidates
write_candidates(sys.argv[2], read_candidates(sys.argv[1]), force=True)
"""


def _kill_writer_at(step: int, source: Path, target: Path) -> int:
    """Fork a writer armed to SIGKILL itself at `step`; its exit status as subprocess gives it (-9: killed)."""
    candidates = read_candidates(source)
    pid = os.fork()
    if pid == 0:  # the child: arm the hook, write, exit without running the parent's clean-up
        code = 1
        try:
            os.environ[KILL_AT] = str(step)
            outputs._step_counter = itertools.count(1)
            write_candidates(target, candidates, force=True)
            code = 0
        finally:
            os._exit(code)
    _, status = os.waitpid(pid, 0)
    return -os.WTERMSIG(status) if os.WIFSIGNALED(status) else os.WEXITSTATUS(status)


@pytest.mark.slow
def test_a_kill_at_any_step_of_the_write_leaves_the_old_or_the_new_result(tmp_path, two_results):
    target = tmp_path / "cand"
    shutil.copytree(two_results / "two", target)
    old, new = listing(two_results / "two"), listing(two_results / "five")
    seen = {"old": 0, "new": 0}
    step = 1
    while True:
        code = _kill_writer_at(step, two_results / "five", target)
        now = listing(target)
        assert now in (old, new), f"killed at step {step}: neither the old nor the new result"
        assert len(read_candidates(target).candidates) == (5 if now == new else 2)
        if code == 0:
            break
        assert code == -signal.SIGKILL
        seen["old" if now == old else "new"] += 1
        if now == new:  # back to the old result for the next step (this write also removes the leftovers)
            write_candidates(target, read_candidates(two_results / "two"), force=True)
        step += 1
    assert seen["old"] >= 5 and seen["new"] >= 1, seen  # every file, the marker, the swap and the cleanup
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cand"]  # the last write removed every leftover


@pytest.mark.slow
def test_learn_killed_while_writing_then_plan_reads_the_old_result(tmp_path, two_results):
    target = tmp_path / "cand"
    shutil.copytree(two_results / "two", target)
    run = concretize("learn", "--traces", two_results / "traces", "--init-facts", "1", "--out", target, "--force",
                     env={**ENV, KILL_AT: "4"})  # fmt: skip
    assert run.returncode == -signal.SIGKILL
    assert listing(target) == listing(two_results / "two")
    run = concretize("plan", "--candidates", target, "--problem", two_results / "traces" / "paper.pddl",
                     "--out", tmp_path / "x.plan")  # fmt: skip
    assert run.returncode == 0, run.stderr
    assert "(2 candidate models;" in run.stdout


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("strace") is None, reason="strace is not installed")
@pytest.mark.parametrize(
    ("call", "when", "left"), [("fsync", 4, "two"), ("renameat2", 1, "two"), ("unlinkat", 3, "five")]
)
def test_a_kill_injected_at_a_system_call_leaves_a_complete_result(tmp_path, two_results, call, when, left):
    """Independently of the hook: strace kills the writer at a system call of its write (a file's
    fsync while staging, the exchange, a removal of the old files after it)."""
    target = tmp_path / "cand"
    shutil.copytree(two_results / "two", target)
    command = ["strace", "-f", "-qq", "-o", "/dev/null", "-e", f"trace={call}", "-e",
               f"inject={call}:signal=SIGKILL:when={when}", sys.executable, "-c", WRITER,
               str(two_results / "five"), str(target)]  # fmt: skip
    done = subprocess.run(command, capture_output=True, text=True, timeout=120, env=ENV)
    assert done.returncode != 0, "the injected kill did not happen"
    assert listing(target) == listing(two_results / left)
    assert len(read_candidates(target).candidates) == (2 if left == "two" else 5)


# --- two writers -----------------------------------------------------------------------------


def test_a_second_run_writing_the_same_output_gets_a_clear_error(tmp_path, two_results):
    """A first writer (a real process) holds --out from before its work to its write; `learn` meanwhile is refused."""
    out = tmp_path / "cand"
    holder = """
import sys
from concretize.learning.candidates import read_candidates, write_candidates
from concretize.outputs import prepare_dir
target = prepare_dir(sys.argv[2], "learn")
print("locked", flush=True)
sys.stdin.readline()  # the work
write_candidates(target, read_candidates(sys.argv[1]))
"""
    first = subprocess.Popen(
        [sys.executable, "-c", holder, str(two_results / "five"), str(out)],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV,
    )  # fmt: skip
    try:
        assert first.stdout.readline() == "locked\n", first.stderr.read()
        second = concretize("learn", "--traces", two_results / "traces", "--out", out, "--force")
        one_error_line(second, f"another concretize run (pid {first.pid}) is writing it")
        assert not out.exists()
    finally:
        first.communicate("go\n", timeout=120)
    assert first.returncode == 0
    assert len(read_candidates(out).candidates) == 5
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cand"]


@pytest.mark.slow
def test_racing_runs_leave_exactly_one_runs_result(tmp_path):
    """The issue's 18 trials, fewer: two `learn --force` runs started together, told apart by --max-changes."""
    out = tmp_path / "cand"
    for trial in range(6):
        runs = [
            subprocess.Popen(
                [sys.executable, "-m", "concretize.cli", "learn", "--traces", str(TINY), "--out", str(out),
                 "--force", "--max-changes", str(changes)],
                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=ENV,
            )
            for changes in (3 + trial % 2, 5)
        ]
        codes = [r.wait(timeout=120) for r in runs]
        errors = [r.stderr.read() for r in runs]
        for code, err in zip(codes, errors, strict=True):
            assert code == 0 or (code == 2 and "is writing it" in err), err
        assert 0 in codes
        manifest = json.loads((out / "manifest.json").read_text())
        winner = manifest["settings"]["max_changes"]
        assert winner in [c for c, code in zip((3 + trial % 2, 5), codes, strict=True) if code == 0]
        read_candidates(out)  # every digest matches: the files are that run's
        assert sorted(p.name for p in tmp_path.iterdir()) == ["cand"]
