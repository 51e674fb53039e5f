"""Outputs that cannot be written are one-line errors (exit 2), found before the work starts.

The issue's 19 tracebacks: an --out naming an existing file, a path under a file, a
directory where a file is expected, a device that is full; and, in a mount namespace of
their own, a read-only file system and a full one (skipped where `unshare` cannot make one).
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from concretize.cli import main
from concretize.data import data_path

BAD = Path(__file__).resolve().parent / "bad_inputs"
FIXTURES = Path(__file__).resolve().parent / "fixtures"
OK = BAD / "ok"
TRACES = BAD / "traces" / "ok"
PACKING = data_path("packing", "domain.pddl")


@pytest.fixture(scope="module")
def cand(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("cand") / "cand"
    assert main(["learn", "--traces", str(TRACES), "--out", str(out)]) == 0
    return out


def _commands(out: str, cand: Path, tmp: Path) -> dict[str, list[str]]:
    """Each command with its output (or one of them) at `out`."""
    return {
        "remove": ["remove", "--predicates", "free", str(OK / "domain.pddl"), str(OK / "problem.pddl"), "--out", out],
        "traces": ["traces", "--domain", str(OK / "domain.pddl"), "--remove", "free", str(OK / "problem.pddl"),
                   "--out", out],
        "learn": ["learn", "--traces", str(TRACES), "--out", out],
        "run --candidates-out": ["run", "--traces", str(TRACES), "--problem", str(TRACES / "p1.pddl"),
                                 "--candidates-out", out, "--out", str(tmp / "run.plan")],
        "compile": ["compile", "--candidates", str(cand), "--problem", str(TRACES / "p1.pddl"), "--threshold", "0.5",
                    "--out", out],
        "report": ["report", str(FIXTURES / "bench_results.jsonl"), "--out", out],
        "solve --out": ["solve", str(OK / "domain.pddl"), str(OK / "problem.pddl"), "--out", out],
        "plan --out": ["plan", "--candidates", str(cand), "--problem", str(TRACES / "p1.pddl"), "--out", out],
        "plan --report": ["plan", "--candidates", str(cand), "--problem", str(TRACES / "p1.pddl"),
                          "--out", str(tmp / "p.plan"), "--report", out],
        "show --out": ["show", "--domain", str(PACKING), "--problem", str(data_path("packing", "paper.pddl")),
                       "--plan", str(data_path("packing", "paper.plan")), "--out", out],
        "demo --visual --out": ["demo", "--visual", "--out", out],
        "bench --results": ["bench", "--suite", "quick", "--only", "packing-box", "--methods", "os", "--results", out],
    }  # fmt: skip


DIRECTORY_OUTPUTS = ["remove", "traces", "learn", "run --candidates-out", "compile"]
CASES = [
    # (command, where the output is, what the message says)
    *((c, "an existing file", "is a file; expected the path of a directory") for c in DIRECTORY_OUTPUTS),
    ("report", "an existing file", "is a file, not a directory"),
    *((c, "under a file", "is a file, not a directory") for c in ("learn", "remove", "traces", "solve --out",
                                                                   "plan --report", "show --out",
                                                                   "demo --visual --out", "bench --results")),
    *((c, "a directory", "is a directory; expected the path of a file") for c in ("solve --out", "plan --out",
                                                                                   "bench --results")),
    ("solve --out", "/dev/full", "/dev/full: cannot write: No space left on device"),
    ("bench --results", "/dev/full", "is not a regular file; --results must be a file that a later run can read back"),
    ("learn", "an empty path", "concretize: error: an output path is empty"),
    ("learn", "/proc", "lies in /proc, where concretize creates no files"),
]  # fmt: skip


@pytest.mark.parametrize(("command", "where", "message"), CASES, ids=[f"{c}-{w}" for c, w, _ in CASES])
def test_an_unwritable_output_is_one_line_and_exit_2(cand, tmp_path, capsys, command, where, message):
    (tmp_path / "file").write_text("mine\n")
    (tmp_path / "dir").mkdir()
    out = {
        "an existing file": tmp_path / "file",
        "under a file": tmp_path / "file" / "sub" / "x",
        "a directory": tmp_path / "dir",
        "/dev/full": Path("/dev/full"),
        "an empty path": "",
        "/proc": Path("/proc/concretize-test/out"),
    }[where]
    code = main(_commands(str(out), cand, tmp_path)[command])
    captured = capsys.readouterr()
    assert code == 2, captured
    lines = [line for line in captured.err.splitlines() if not line.startswith("models ")]
    assert lines == [lines[0]] and lines[0].startswith("concretize: error: "), captured.err
    assert message in lines[0] and "Traceback" not in captured.err
    assert "models searched" not in captured.out and "record(s) written" not in captured.out  # no work done
    assert (tmp_path / "file").read_text() == "mine\n"


NAMESPACE = shutil.which("unshare") and subprocess.run(["unshare", "-rm", "true"], capture_output=True).returncode == 0


def _in_own_mounts(script: str, tmp_path: Path) -> subprocess.CompletedProcess:
    """Run `script` (sh) as root of a user and mount namespace of its own: its mounts vanish with it."""
    return subprocess.run(
        ["unshare", "-rm", "sh", "-c", script], capture_output=True, text=True, timeout=300, cwd=tmp_path
    )


@pytest.mark.slow
@pytest.mark.skipif(not NAMESPACE, reason="no user/mount namespace here")
def test_a_read_only_file_system_is_found_before_the_search(tmp_path):
    (tmp_path / "ro").mkdir()
    learn = f"{sys.executable} -m concretize.cli learn --traces {TRACES} --out ro/cand"
    run = _in_own_mounts(f"mount -t tmpfs -o ro tmpfs ro && {learn}", tmp_path)
    assert run.returncode == 2, run.stderr
    assert run.stderr.startswith("concretize: error: ro/cand: cannot write in ")
    assert "Read-only file system" in run.stderr
    assert "models searched" not in run.stdout


@pytest.mark.slow
@pytest.mark.skipif(not NAMESPACE, reason="no user/mount namespace here")
def test_a_full_disk_is_found_before_the_search(tmp_path):
    (tmp_path / "full").mkdir()
    fill = "dd if=/dev/zero of=full/filler bs=64k 2>/dev/null; true"
    learn = f"{sys.executable} -m concretize.cli learn --traces {TRACES} --out full/cand"
    run = _in_own_mounts(f"mount -t tmpfs -o size=512k tmpfs full && {fill} && {learn}", tmp_path)
    assert run.returncode == 2, run.stderr
    assert run.stderr.startswith("concretize: error: full/cand: no space left on its file system")
    assert "models searched" not in run.stdout


@pytest.mark.slow
@pytest.mark.skipif(not NAMESPACE, reason="no user/mount namespace here")
def test_a_disk_that_fills_during_the_work_is_a_clear_error_and_keeps_the_old_result(tmp_path, cand):
    """The disk fills after the checks: the search (BF on the packing traces, a fraction of a second) is
    stopped (SIGSTOP) once its output is locked, the disk filled, the search resumed. One line, exit 2,
    the old result intact."""
    traces = tmp_path / "traces"
    problems = [str(data_path("packing", f"{n}.pddl")) for n in ("paper", "train2")]
    assert main(["traces", "--domain", str(PACKING), "--remove", "not_fragile", *problems, "--out", str(traces)]) == 0
    (tmp_path / "small").mkdir()
    fill = "dd if=/dev/zero of=small/filler bs=4k 2>/dev/null; true"
    learn = f"{sys.executable} -m concretize.cli learn --traces {traces} --out small/cand --force --method bf"
    script = (
        f"mount -t tmpfs -o size=2m tmpfs small && cp -r {cand} small/cand && "
        f"{learn} > out.txt 2> err.txt & pid=$!; "
        "while [ ! -e small/.cand.lock ] && kill -0 $pid 2>/dev/null; do sleep 0.002; done; "
        f"kill -STOP $pid; {fill}; kill -CONT $pid; wait $pid; echo $?; cat err.txt; ls -a small/cand"
    )
    run = _in_own_mounts(script, tmp_path)
    rc, *rest = [line for line in run.stdout.splitlines() if not line.startswith("models ")]
    assert rc == "2", run.stdout + run.stderr
    assert rest[0].startswith("concretize: error: small/cand: cannot write: No space left on device"), rest
    assert "Traceback" not in run.stdout
    assert sorted(rest[1:]) == sorted([".", "..", *(p.name for p in cand.iterdir())])  # the old result
