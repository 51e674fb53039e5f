"""Issue 25, the commands' own inputs and outputs: `suggest --out`, FIFOs and devices as inputs, a plan
written into a trace directory, options checked before the work, what a message names, `show`."""

from __future__ import annotations

import os
import shutil
import threading
import time
from pathlib import Path

import pytest

from concretize.cli import main
from concretize.data import data_path
from concretize.outputs import MARKER

BAD = Path(__file__).resolve().parent / "bad_inputs"
TINY = BAD / "traces" / "ok"
PACKING = data_path("packing", "domain.pddl")


@pytest.fixture(scope="module")
def packing(tmp_path_factory) -> Path:
    """The packing traces (not_fragile removed) and their candidates."""
    d = tmp_path_factory.mktemp("packing")
    assert main(["traces", "--domain", str(PACKING), "--remove", "not_fragile", str(data_path("packing", "paper.pddl")),
                 "--out", str(d / "traces")]) == 0  # fmt: skip
    assert main(["learn", "--traces", str(d / "traces"), "--out", str(d / "cand")]) == 0
    return d


def error_line(capsys, code: int) -> str:
    captured = capsys.readouterr()
    assert code == 2, captured
    lines = [line for line in captured.err.splitlines() if not line.startswith(("models ", "suggest: "))]
    assert len(lines) == 1 and lines[0].startswith("concretize: error: "), captured.err
    assert "ranked" not in captured.out  # found before the ranking
    return lines[0]


# --- suggest --generate --out (item 3) ------------------------------------------------------------


def _suggest(packing: Path, out, *extra: str) -> int:
    return main(["suggest", "--candidates", str(packing / "cand"), "--generate", "packing", "--count", "2",
                 "--out", str(out), *extra])  # fmt: skip


def test_suggest_out_writes_a_directory_whole_and_replaces_it_only_with_force(packing, tmp_path, capsys):
    out = tmp_path / "pool"
    assert _suggest(packing, out) == 0
    assert sorted(p.name for p in out.iterdir()) == [MARKER, "p01.pddl", "p02.pddl"]
    capsys.readouterr()
    assert "pass --force" in error_line(capsys, _suggest(packing, out))
    assert _suggest(packing, out, "--force") == 0


@pytest.mark.parametrize(
    ("where", "message"),
    [
        ("a user's directory", "concretize replaces only its own results"),
        ("a candidate directory", "holds a result of `concretize learn`"),
        ("inside a trace directory", "a result of `concretize traces` that holds only what that command wrote"),
        ("an existing file", "is a file; expected the path of a directory"),
        ("/proc/x", "lies in /proc, where concretize creates no files"),
        ("a dangling link", "is a dangling symbolic link"),
    ],
)
def test_suggest_out_is_refused_before_the_ranking(packing, tmp_path, capsys, where, message):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "p01.pddl").write_text("my own problem\n")
    (tmp_path / "file").write_text("mine\n")
    (tmp_path / "link").symlink_to(tmp_path / "nowhere" / "pool")
    shutil.copytree(packing / "cand", tmp_path / "other")
    out = {
        "a user's directory": mine,
        "a candidate directory": tmp_path / "other",
        "inside a trace directory": packing / "traces" / "pool",
        "an existing file": tmp_path / "file",
        "/proc/x": Path("/proc/x"),
        "a dangling link": tmp_path / "link",
    }[where]
    before = {p: p.read_bytes() for p in (tmp_path / "other").iterdir()}
    assert message in error_line(capsys, _suggest(packing, out, "--force"))
    assert (mine / "p01.pddl").read_text() == "my own problem\n" and (tmp_path / "file").read_text() == "mine\n"
    assert {p: p.read_bytes() for p in (tmp_path / "other").iterdir()} == before
    assert not (packing / "traces" / "pool").exists()


# --- a plan into a trace directory (item 16) --------------------------------------------------------


def test_plan_into_a_trace_directory_is_refused_and_learn_still_reads_it(packing, tmp_path, capsys):
    traces = packing / "traces"
    code = main(["plan", "--candidates", str(packing / "cand"), "--problem", str(traces / "paper.pddl"),
                 "--out", str(traces / "robust.plan")])  # fmt: skip
    assert "a result of `concretize traces`" in error_line(capsys, code)
    assert not (traces / "robust.plan").exists()
    assert main(["learn", "--traces", str(traces), "--out", str(tmp_path / "c")]) == 0


# --- FIFOs and devices as inputs (item 14) -------------------------------------------------------


def test_a_fifo_nobody_writes_is_refused_at_once(tmp_path, capsys):
    fifo = tmp_path / "p.pddl"
    os.mkfifo(fifo)
    code = main(["check", str(TINY / "domain.pddl"), str(fifo)])
    assert "is a pipe with nothing to read" in error_line(capsys, code)


def test_a_fifo_someone_writes_is_read(tmp_path, capsys):
    """As `<(...)` gives: a pipe with a writer. The writer closes once the reader has drained it."""
    import fcntl
    import struct
    import termios

    fifo = tmp_path / "p.pddl"
    os.mkfifo(fifo)
    fd = os.open(fifo, os.O_RDWR)  # a writer (and a reader, so that the open does not wait)
    os.write(fd, (TINY / "p1.pddl").read_bytes())

    def close_when_drained():
        while struct.unpack("i", fcntl.ioctl(fd, termios.FIONREAD, b"\0" * 4))[0]:
            time.sleep(0.001)
        os.close(fd)

    t = threading.Thread(target=close_when_drained)
    t.start()
    assert main(["check", str(TINY / "domain.pddl"), str(fifo)]) == 0
    t.join(timeout=10)


def test_a_fifo_in_a_trace_directory_is_refused(tmp_path, capsys):
    traces = tmp_path / "traces"
    traces.mkdir()
    for name in ("domain.pddl", "p1.pddl"):
        (traces / name).write_bytes((TINY / name).read_bytes())
    os.mkfifo(traces / "p1.plan")
    code = main(["learn", "--traces", str(traces), "--out", str(tmp_path / "c")])
    assert "p1.plan: is not a regular file" in error_line(capsys, code)


def test_a_fifo_in_a_candidate_directory_is_refused(packing, tmp_path, capsys):
    cand = tmp_path / "cand"
    shutil.copytree(packing / "cand", cand)
    (cand / "candidate_01.pddl").unlink()
    os.mkfifo(cand / "candidate_01.pddl")
    code = main(["plan", "--candidates", str(cand), "--problem", str(packing / "traces" / "paper.pddl"),
                 "--out", str(tmp_path / "x.plan")])  # fmt: skip
    assert "candidate_01.pddl: is a pipe with nothing to read" in error_line(capsys, code)


@pytest.mark.parametrize("device", ["/dev/zero", "/dev/null", "/dev/urandom"])
def test_a_device_is_refused_as_an_input(capsys, device):
    if not os.path.exists(device):
        pytest.skip(f"no {device}")
    code = main(["check", str(TINY / "domain.pddl"), device])
    assert f"{device}: is a device or a socket, not a file" in error_line(capsys, code)


def test_a_large_file_is_called_too_large(tmp_path, capsys):
    big = tmp_path / "big.pddl"
    with open(big, "wb") as f:
        f.truncate(70 << 20)  # sparse: 70 MiB of nothing, no disk used
    code = main(["check", str(TINY / "domain.pddl"), str(big)])
    line = error_line(capsys, code)
    assert "is too large: 70.0 MiB, more than the 64 MiB" in line and "not a file" not in line


# --- options checked up front, named as given (item 11) --------------------------------------------


@pytest.mark.parametrize(
    ("option", "message"),
    [
        (["--plan-time-limit", "-1"], "--plan-time-limit must be positive and finite, got -1"),
        (["--caution", "2"], "--caution must be between 0 and 1, got 2"),
        (["--max-worlds", "0"], "--max-worlds must be at least 1, got 0"),
        (["--samples", "-5"], "--samples must be at least 1, got -5"),
    ],
)
def test_run_checks_every_option_before_learning(tmp_path, capsys, option, message):
    code = main(["run", "--traces", str(TINY), "--problem", str(TINY / "p1.pddl"), "--out", str(tmp_path / "r.plan"),
                 *option])  # fmt: skip
    captured = capsys.readouterr()
    assert code == 2 and f"concretize: error: {message}" in captured.err, captured.err
    assert "learned" not in captured.out


def test_bench_refuses_a_method_its_suite_does_not_run(tmp_path, capsys):
    code = main(["bench", "--suite", "quick", "--methods", "teach", "--results", str(tmp_path / "r.jsonl")])
    assert "--methods teach: not a method of suite 'quick'" in error_line(capsys, code)
    assert not (tmp_path / "r.jsonl").exists()


# --- show (item 15) ----------------------------------------------------------------------------------


def test_show_refuses_a_container_predicate_of_another_arity(tmp_path, capsys):
    text = PACKING.read_text()
    assert "(in_container ?i - item ?c - container)" not in text  # the packing domain has none: add one of arity 1
    domain = tmp_path / "domain.pddl"
    domain.write_text(text.replace("(:predicates", "(:predicates (in_container ?i - item)", 1))
    problem = tmp_path / "p.pddl"
    problem.write_text(data_path("packing", "paper.pddl").read_text().replace("(:init", "(:init (in_container i1)", 1))
    code = main(["show", "--domain", str(domain), "--problem", str(problem), "--plan",
                 str(data_path("packing", "paper.plan")), "--out", str(tmp_path / "x.png")])  # fmt: skip
    assert "where in_container has 2 argument(s)" in error_line(capsys, code)
