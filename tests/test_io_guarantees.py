"""Issue 25, data lost or corrupted: what the outputs keep on real file systems, and the streams.

Mount points are emulated (rename(2) made to fail with EBUSY, as on a tmpfs or a bind mount;
benchmarks/hostile.py tries real ones in a mount namespace of its own); kills at every step
of a unit's write are real (a forked writer SIGKILLs itself, CONCRETIZE_TEST_KILL_AT); the
streams are real (a child process with stderr on /dev/full or closed).
"""

from __future__ import annotations

import errno
import itertools
import os
import signal
import stat
import subprocess
import sys
import warnings
from pathlib import Path

import pytest

from concretize import outputs
from concretize.cli import main
from concretize.errors import Interrupted, OutputError, OutputWarning
from concretize.learning.candidates import read_candidates, write_candidates
from concretize.outputs import KILL_AT, MARKER, commit, prepare_dir, prepare_file

BAD = Path(__file__).resolve().parent / "bad_inputs"
TINY = BAD / "traces" / "ok"  # one trace, learned in milliseconds
ENV = {**os.environ, "PYTHONHASHSEED": "0"}


def concretize(*argv, env=None, **kw) -> subprocess.CompletedProcess:
    command = [sys.executable, "-m", "concretize.cli", *map(str, argv)]
    return subprocess.run(command, capture_output=True, text=True, timeout=120, env=env or ENV, **kw)


@pytest.fixture(scope="module")
def cand(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("cand") / "cand"
    assert main(["learn", "--traces", str(TINY), "--out", str(out)]) == 0
    return out


def mode(path: Path) -> int:
    return stat.S_IMODE(os.stat(path).st_mode)


# --- modes and links (items 7, 8) ---------------------------------------------------------------


def test_a_replaced_file_keeps_its_mode(tmp_path):
    target = tmp_path / "robust.plan"
    target.write_text("old\n")
    target.chmod(0o600)
    prepare_file(target).write("new\n")
    assert target.read_text() == "new\n" and mode(target) == 0o600


def test_a_replaced_directory_keeps_its_modes(tmp_path, cand):
    out = tmp_path / "cand"
    write_candidates(out, read_candidates(cand))
    out.chmod(0o700)
    (out / "manifest.json").chmod(0o600)
    write_candidates(out, read_candidates(cand), force=True)
    assert mode(out) == 0o700 and mode(out / "manifest.json") == 0o600


def test_a_hard_link_is_the_same_output(tmp_path):
    a, b = tmp_path / "a.jsonl", tmp_path / "b.jsonl"
    a.write_text("")
    os.link(a, b)
    first = prepare_file(a)
    try:
        with pytest.raises(OutputError, match="same file as"):
            prepare_file(b)
    finally:
        first.release()


def test_a_hard_link_is_locked_against_another_run(tmp_path):
    a, b = tmp_path / "a.jsonl", tmp_path / "b.jsonl"
    a.write_text("")
    os.link(a, b)
    holder = "import sys; from concretize.outputs import prepare_file; o = prepare_file(sys.argv[1]); " \
             "print('locked', flush=True); sys.stdin.readline()"  # fmt: skip
    first = subprocess.Popen([sys.executable, "-c", holder, str(a)], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                             text=True, env=ENV)  # fmt: skip
    try:
        assert first.stdout.readline() == "locked\n"
        with pytest.raises(OutputError, match="another concretize run is writing it under another name"):
            prepare_file(b)
    finally:
        first.communicate("\n", timeout=60)


def test_a_hard_linked_file_is_replaced_with_its_mode_and_a_warning(tmp_path):
    a, b = tmp_path / "a.plan", tmp_path / "b.plan"
    a.write_text("old\n")
    a.chmod(0o600)
    os.link(a, b)
    with pytest.warns(OutputWarning, match="1 other hard link"):
        prepare_file(a).write("new\n")
    assert a.read_text() == "new\n" and b.read_text() == "old\n"
    assert mode(a) == 0o600


# --- mount points (item 2) ------------------------------------------------------------------------


def _busy_rename(monkeypatch, target: Path) -> None:
    """rename(2) of `target` itself fails as on a mount point (EBUSY); renames inside it work."""
    real_rename, real_replace = os.rename, os.replace

    def rename(src, dst, *a, **kw):
        if Path(dst) == target or Path(src) == target:
            raise OSError(errno.EBUSY, "Device or resource busy", os.fspath(dst))
        return real_rename(src, dst, *a, **kw)

    def replace(src, dst, *a, **kw):
        if Path(dst) == target:
            raise OSError(errno.EBUSY, "Device or resource busy", os.fspath(dst))
        return real_replace(src, dst, *a, **kw)

    monkeypatch.setattr(os, "rename", rename)
    monkeypatch.setattr(os, "replace", replace)
    monkeypatch.setattr(outputs, "_exchange", lambda a, b: (_ for _ in ()).throw(
        OSError(errno.EBUSY, "Device or resource busy")) if Path(b) == target else False)  # fmt: skip


@pytest.mark.parametrize("found", ["before", "by its rename"])
def test_a_mount_point_directory_is_written_inside_it(tmp_path, cand, monkeypatch, found):
    out = tmp_path / "cand"
    write_candidates(out, read_candidates(cand))
    (out / "extra.pddl").write_text("stale\n")  # an old file of ours, not in the new result
    marker = outputs.read_marker(out)
    marker["sha256"]["extra.pddl"] = outputs.sha256(b"stale\n")
    (out / MARKER).write_text(__import__("json").dumps(marker))
    _busy_rename(monkeypatch, out.resolve())
    if found == "before":
        monkeypatch.setattr(outputs, "_is_mount_point", lambda p: p == out.resolve())
    with pytest.warns(OutputWarning, match="its files are replaced one by one, each atomically"):
        write_candidates(out, read_candidates(cand), force=True)
    assert len(read_candidates(out).candidates) == 1
    assert sorted(p.name for p in out.iterdir()) == sorted(p.name for p in cand.iterdir())
    assert not outputs.incomplete(out)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cand"]


def test_a_kill_inside_a_mount_point_leaves_a_directory_concretize_can_replace(tmp_path, cand, monkeypatch):
    out = tmp_path / "cand"
    write_candidates(out, read_candidates(cand))
    monkeypatch.setattr(outputs, "_is_mount_point", lambda p: p == out.resolve())
    cs = read_candidates(cand)
    for step in itertools.count(1):
        pid = os.fork()
        if pid == 0:
            code = 1
            try:
                warnings.simplefilter("ignore")
                os.environ[KILL_AT] = str(step)
                outputs._step_counter = itertools.count(1)
                write_candidates(out, cs, force=True)
                code = 0
            finally:
                os._exit(code)
        _, status = os.waitpid(pid, 0)
        with pytest.warns(OutputWarning):
            write_candidates(out, cs, force=True)  # the killed write's directory is still ours
        assert not outputs.incomplete(out) and len(read_candidates(out).candidates) == 1
        assert not [p for p in out.iterdir() if ".tmp-" in p.name]  # the staging directory inside was removed
        if os.WIFEXITED(status):
            break
    assert step > 4


def test_a_mount_point_file_is_rewritten_in_place(tmp_path, monkeypatch):
    target = tmp_path / "robust.plan"
    target.write_text("old\n")
    _busy_rename(monkeypatch, target.resolve())
    with pytest.warns(OutputWarning, match="rewritten in place"):
        prepare_file(target).write("new\n")
    assert target.read_text() == "new\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["robust.plan"]


# --- several files as one (item 5) ---------------------------------------------------------------


def _kill_unit_at(step: int, tmp_path: Path, files: dict | None = None) -> int:
    pid = os.fork()
    if pid == 0:
        code = 1
        try:
            os.environ[KILL_AT] = str(step)
            outputs._step_counter = itertools.count(1)
            plan, report = prepare_file(tmp_path / "x.plan"), prepare_file(tmp_path / "x.plan.json")
            directory = prepare_dir(tmp_path / "cand", "learn", force=True)
            plan.stage("new plan\n")
            report.stage("new report\n")
            directory.stage(files or {"a.txt": "new\n"})
            commit(plan, report, directory)
            code = 0
        finally:
            os._exit(code)
    _, status = os.waitpid(pid, 0)
    return status


def test_a_unit_killed_at_any_step_is_old_or_new_after_the_next_prepare(tmp_path):
    seen = set()
    for step in itertools.count(1):
        for p in tmp_path.iterdir():
            outputs._remove(p)
        (tmp_path / "x.plan").write_text("old plan\n")
        (tmp_path / "x.plan.json").write_text("old report\n")
        prepare_dir(tmp_path / "cand", "learn").write({"a.txt": "old\n"})
        status = _kill_unit_at(step, tmp_path)
        for name in ("x.plan", "x.plan.json", "cand"):  # the next run prepares one of them: the unit is finished
            prepare_dir(tmp_path / name, "learn", force=True).release() if name == "cand" else \
                prepare_file(tmp_path / name).release()  # fmt: skip
            state = ((tmp_path / "x.plan").read_text().split()[0], (tmp_path / "x.plan.json").read_text().split()[0],
                     (tmp_path / "cand" / "a.txt").read_text().split()[0])  # fmt: skip
            assert state in (("old",) * 3, ("new",) * 3), (step, name, state)
            seen.add(state[0])
        assert sorted(p.name for p in tmp_path.iterdir()) == ["cand", "x.plan", "x.plan.json"]
        if os.WIFEXITED(status):
            break
    assert seen == {"old", "new"}


def test_a_unit_whose_directory_is_written_again_alike_is_swapped_with_the_rest(tmp_path):
    """The next run took a unit's directory as swapped in already when the old one's marker was the new
    one's (the same candidates learned again): a new plan and report beside the old directory."""
    seen = set()
    for step in itertools.count(1):
        for p in tmp_path.iterdir():
            outputs._remove(p)
        (tmp_path / "x.plan").write_text("old plan\n")
        (tmp_path / "x.plan.json").write_text("old report\n")
        prepare_dir(tmp_path / "cand", "learn").write({"a.txt": "same\n"})
        names = ("x.plan", "x.plan.json", "cand")
        before = [os.stat(tmp_path / n).st_ino for n in names]
        status = _kill_unit_at(step, tmp_path, {"a.txt": "same\n"})
        prepare_file(tmp_path / "x.plan").release()
        changed = {os.stat(tmp_path / n).st_ino != b for n, b in zip(names, before, strict=True)}
        assert len(changed) == 1, (step, changed)
        assert (tmp_path / "x.plan").read_text().split()[0] == ("new" if True in changed else "old")
        seen |= changed
        if os.WIFEXITED(status):
            break
    assert seen == {False, True}


# --- devices, names, the environment (items 11, 15) ----------------------------------------------


def test_plan_to_a_device_needs_a_report_path(tmp_path, capsys):
    cand = tmp_path / "cand"
    assert main(["learn", "--traces", str(TINY), "--out", str(cand)]) == 0
    capsys.readouterr()
    code = main(["plan", "--candidates", str(cand), "--problem", str(TINY / "p1.pddl"), "--out", "/dev/null"])
    err = capsys.readouterr().err
    assert code == 2 and "give --report" in err, err
    assert not Path("/dev/null.json").exists()
    code = main(["plan", "--candidates", str(cand), "--problem", str(TINY / "p1.pddl"), "--out", "/dev/null",
                 "--report", str(tmp_path / "r.json")])  # fmt: skip
    assert code == 0 and (tmp_path / "r.json").exists()


@pytest.mark.parametrize("path", ["/dev/concretize-test.json", "/proc/x", "/sys/x/y"])
def test_no_file_is_created_in_dev_proc_or_sys(path):
    with pytest.raises(OutputError, match=r"lies in /(dev|proc|sys), where concretize creates no files"):
        prepare_file(path)
    assert not Path(path).exists()


def test_a_dangling_symlink_to_a_missing_directory_is_a_clear_error(tmp_path):
    (tmp_path / "link").symlink_to(tmp_path / "nowhere" / "x.plan")
    with pytest.raises(OutputError, match="dangling symbolic link"):
        prepare_file(tmp_path / "link")
    assert not (tmp_path / "nowhere").exists()


def test_a_nul_in_a_name_is_a_clear_error(tmp_path, capsys):
    with pytest.raises(OutputError, match="NUL character"):
        prepare_file(f"{tmp_path}/a\0b")
    assert main(["learn", "--traces", f"{TINY}\0x", "--out", str(tmp_path / "c")]) == 2
    assert "NUL character" in capsys.readouterr().err


def test_a_kill_step_that_is_no_number_is_an_error_before_the_work(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv(KILL_AT, "soon")
    assert main(["learn", "--traces", str(TINY), "--out", str(tmp_path / "c")]) == 2
    err = capsys.readouterr().err
    assert f"{KILL_AT} must be a step number" in err and "Traceback" not in err
    assert not (tmp_path / "c").exists()


@pytest.mark.slow  # draws the pictures in a process of its own
def test_a_bogus_mplbackend_is_ignored(tmp_path, monkeypatch):
    from concretize.data import data_path

    monkeypatch.setenv("MPLBACKEND", "bogus")
    code = concretize("show", "--domain", data_path("packing", "domain.pddl"), "--problem",
                      data_path("packing", "paper.pddl"), "--plan", data_path("packing", "paper.plan"),
                      "--out", tmp_path / "x.png", env={**ENV, "MPLBACKEND": "bogus"})  # fmt: skip
    assert code.returncode == 0, code.stderr
    assert (tmp_path / "x.png").exists() and (tmp_path / "x.gif").exists()


# --- standard streams (item 4) --------------------------------------------------------------------


@pytest.mark.parametrize("stderr", ["/dev/full", "closed"])
def test_progress_on_a_full_or_closed_stderr_never_stops_a_run(tmp_path, stderr):
    out = tmp_path / "cand"
    learn = f"{sys.executable} -m concretize.cli learn --traces {TINY} --out {out}"
    redirect = "2>&-" if stderr == "closed" else "2>/dev/full"
    run = subprocess.run(f"{learn} {redirect}", shell=True, capture_output=True, text=True, timeout=120, env=ENV)
    assert run.returncode == 0, run.stdout
    assert len(read_candidates(out).candidates) == 1
    assert sorted(p.name for p in out.iterdir() if p.name.startswith(".")) == [MARKER]


def test_a_full_stdout_is_an_error_after_the_result_is_written(tmp_path):
    out = tmp_path / "cand"
    run = subprocess.run(f"{sys.executable} -m concretize.cli learn --traces {TINY} --out {out} >/dev/full",
                         shell=True, capture_output=True, text=True, timeout=120, env=ENV)  # fmt: skip
    assert run.returncode == 2
    assert "concretize: error: cannot write to standard output: No space left on device" in run.stderr
    assert "Traceback" not in run.stderr and "Exception ignored" not in run.stderr
    assert len(read_candidates(out).candidates) == 1


def test_an_ascii_stream_prints_a_non_ascii_path(tmp_path):
    out = tmp_path / "kandidaten-é"
    run = concretize("learn", "--traces", TINY, "--out", out, env={**ENV, "PYTHONIOENCODING": "ascii"})
    assert run.returncode == 0, run.stderr
    assert "kandidaten-\\xe9" in run.stdout
    assert len(read_candidates(out).candidates) == 1


# --- signals in pairs (item 6) --------------------------------------------------------------------


def test_a_second_signal_lets_the_partial_result_be_written_a_third_stops():
    from concretize.cli.signals import stop_on_signals

    with stop_on_signals():
        with pytest.raises(Interrupted):
            signal.raise_signal(signal.SIGINT)
        signal.raise_signal(signal.SIGTERM)  # Ctrl-C twice: the write goes on
        with pytest.raises(Interrupted):
            signal.raise_signal(signal.SIGINT)


def test_a_third_signal_while_the_outputs_are_released_waits_for_the_release_and_exits_130(tmp_path, monkeypatch,
                                                                                            capsys):  # fmt: skip
    """A third signal during release_all (the end of every command) escaped the entry point, a traceback
    (hostile.py sig-three-run), and the outputs not released yet kept their temporary files."""
    from concretize.cli import signals

    release = outputs.release_all

    def interrupted_release():
        prepare_file(tmp_path / "x.plan").stage("new\n")  # an output the command left staged
        signals._received[:] = [signal.SIGINT, signal.SIGINT]  # two signals came before
        os.kill(os.getpid(), signal.SIGINT)
        release()

    monkeypatch.setattr(outputs, "release_all", interrupted_release)
    try:
        code = main(["learn", "--traces", str(TINY), "--out", str(tmp_path / "cand")])
    except KeyboardInterrupt:
        code = None
    assert code == 130 and capsys.readouterr().err.endswith("concretize: interrupted\n")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cand"]


@pytest.mark.slow
def test_run_writes_its_candidates_plan_and_report_as_one_unit(tmp_path):
    """`run --candidates-out` killed at every step of its writes: after the next run prepares the plan, the
    candidates, the plan and the report are all the old ones or all new ones (each new one is a new inode)."""
    argv = ["run", "--traces", TINY, "--problem", TINY / "p1.pddl", "--out", tmp_path / "x.plan",
            "--candidates-out", tmp_path / "cand", "--force"]  # fmt: skip
    names = ("cand", "x.plan", "x.plan.json")
    seen = set()
    assert concretize(*argv).returncode == 0
    for step in itertools.count(1):
        before = [os.stat(tmp_path / n).st_ino for n in names]  # the last complete result, old or new
        run = concretize(*argv, env={**ENV, KILL_AT: str(step)})
        prepare_file(tmp_path / "x.plan").release()  # the next run: finishes a unit the kill left half-renamed
        changed = {os.stat(tmp_path / n).st_ino != b for n, b in zip(names, before, strict=True)}
        assert len(changed) == 1, (step, changed)
        seen |= changed
        read_candidates(tmp_path / "cand")
        if run.returncode == 0:
            break
        assert run.returncode == -signal.SIGKILL
    assert seen == {False, True} and step > 8


def test_a_hard_link_of_an_input_is_refused_as_an_output(tmp_path, capsys):
    problem = tmp_path / "p.pddl"
    problem.write_bytes((BAD / "ok" / "problem.pddl").read_bytes())
    os.link(problem, tmp_path / "link.pddl")
    code = main(["solve", str(BAD / "ok" / "domain.pddl"), str(problem), "--out", str(tmp_path / "link.pddl")])
    assert code == 2 and "is the same file as the input" in capsys.readouterr().err
    assert (tmp_path / "link.pddl").read_bytes() == problem.read_bytes()


def test_a_symlink_loop_is_refused_as_an_output(tmp_path):
    (tmp_path / "x.plan").symlink_to("x.plan")
    with pytest.raises(OutputError, match="symbolic link that loops"):
        prepare_file(tmp_path / "x.plan")
    assert (tmp_path / "x.plan").is_symlink()


def test_a_name_too_long_is_a_clear_error(tmp_path):
    with pytest.raises(OutputError, match="File name too long"):
        prepare_file(tmp_path / ("x" * 300))


def test_no_output_anywhere_under_a_directory_another_command_wrote(tmp_path, cand):
    with pytest.raises(OutputError, match="a result of `concretize learn`"):
        prepare_file(cand / "new" / "table1.md")
    assert not (cand / "new").exists()


def test_a_third_signal_while_staging_leaves_no_temporary_file(tmp_path, monkeypatch):
    target = tmp_path / "x.plan"
    target.write_text("old\n")
    real = outputs._write_new

    def interrupted(path, data, mode, replace=False):
        real(path, data[:1], mode, replace)
        raise Interrupted(signal.SIGINT)

    monkeypatch.setattr(outputs, "_write_new", interrupted)
    with pytest.raises(Interrupted):
        prepare_file(target).write("new\n")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.plan"] and target.read_text() == "old\n"


# --- readers never take a half-replaced result as whole ------------------------------------------


def _old_unit(tmp_path: Path) -> None:
    for p in tmp_path.iterdir():
        outputs._remove(p)
    (tmp_path / "x.plan").write_text("old plan\n")
    (tmp_path / "x.plan.json").write_text("old report\n")
    prepare_dir(tmp_path / "cand", "learn").write({"a.txt": "old\n"})


@pytest.mark.parametrize("first", ["x.plan", "x.plan.json", "cand/a.txt"])
def test_a_reader_after_a_unit_killed_at_any_step_reads_it_old_or_new(tmp_path, first):
    """Between a kill among a unit's renames and the next write, a reader saw a new plan beside an old
    report (or candidates): the reader now finishes the unit first (no run holds it)."""
    from concretize.strips.pddl_io import read_input

    seen = set()
    for step in itertools.count(1):
        _old_unit(tmp_path)
        status = _kill_unit_at(step, tmp_path)
        read = {first: read_input(tmp_path / first).split()[0]}
        for name in ("x.plan", "x.plan.json", "cand/a.txt"):
            read.setdefault(name, read_input(tmp_path / name).split()[0])
        state = tuple(read[n].decode() for n in ("x.plan", "x.plan.json", "cand/a.txt"))
        assert state in (("old",) * 3, ("new",) * 3), (step, state)
        assert not [p for p in tmp_path.iterdir() if p.name.endswith(".unit")]
        seen.add(state[0])
        if os.WIFEXITED(status):
            break
    assert seen == {"old", "new"}


def test_a_reader_of_a_unit_part_that_cannot_be_finished_refuses_it(tmp_path):
    """Killed among the renames, in a directory the reader may not write: refused, not read as whole."""
    from concretize.errors import InputError
    from concretize.strips.pddl_io import read_input

    for step in itertools.count(1):
        _old_unit(tmp_path)
        status = _kill_unit_at(step, tmp_path)
        if (tmp_path / "x.plan").read_text() != (tmp_path / "x.plan.json").read_text().replace("report", "plan"):
            break  # a half-renamed unit
        assert not os.WIFEXITED(status), "no step left the unit half-renamed"
    os.chmod(tmp_path, 0o555)
    try:
        if os.access(tmp_path, os.W_OK):
            pytest.skip("running as root: a read-only directory is writable")
        with pytest.raises(InputError, match="whose replacement was stopped half-way") as err:
            read_input(tmp_path / "x.plan")
        assert "the next concretize run that writes it finishes it" in str(err.value.message)
    finally:
        os.chmod(tmp_path, 0o755)


def _kill_inside_at(step: int, out: Path) -> int:
    pid = os.fork()
    if pid == 0:
        code = 1
        try:
            warnings.simplefilter("ignore")
            os.environ[KILL_AT] = str(step)
            outputs._step_counter = itertools.count(1)
            prepare_dir(out, "learn", force=True).write({"a.txt": "new\n", "b.txt": "new\n"})
            code = 0
        finally:
            os._exit(code)
    _, status = os.waitpid(pid, 0)
    return status


def test_a_reader_of_a_mount_point_killed_midway_reads_it_old_or_new(tmp_path, monkeypatch):
    """A mount-point directory killed among its file-by-file renames held old and new files, marked
    incomplete, and readers used the mix: a reader now finishes it from the staging directory inside."""
    from concretize.strips.pddl_io import read_input

    out = tmp_path / "out"
    monkeypatch.setattr(outputs, "_is_mount_point", lambda p: p == out.resolve())
    seen = set()
    for step in itertools.count(1):
        outputs._remove(out)
        out.mkdir()  # a mount point is there before any write
        with pytest.warns(OutputWarning):
            prepare_dir(out, "learn").write({"a.txt": "old\n", "b.txt": "old\n"})
        status = _kill_inside_at(step, out)
        state = (read_input(out / "b.txt").decode(), read_input(out / "a.txt").decode())
        assert state in (("old\n",) * 2, ("new\n",) * 2), (step, state)
        assert not outputs.incomplete(out)
        seen.add(state[0])
        if os.WIFEXITED(status):
            break
    assert seen == {"old\n", "new\n"} and step > 4


def test_a_mount_point_killed_midway_without_its_staging_is_refused_by_readers(tmp_path, monkeypatch, cand):
    from concretize.errors import InputError
    from concretize.strips.pddl_io import read_input

    out = tmp_path / "out"
    monkeypatch.setattr(outputs, "_is_mount_point", lambda p: p == out.resolve())
    for step in itertools.count(1):
        outputs._remove(out)
        out.mkdir()  # a mount point is there before any write
        with pytest.warns(OutputWarning):
            prepare_dir(out, "learn").write({"a.txt": "old\n", "b.txt": "old\n"})
        _kill_inside_at(step, out)
        if outputs.incomplete(out) and (out / "a.txt").read_text() == "new\n":
            break  # one file renamed, the other not yet
    for staging in out.glob(".out.tmp-*"):
        outputs._remove(staging)
    with pytest.raises(InputError, match="was stopped half-way: it holds old and new files"):
        read_input(out / "b.txt")
    with pytest.raises(InputError, match="was stopped half-way"):
        read_candidates(out)
    with pytest.warns(OutputWarning):
        prepare_dir(out, "learn", force=True).write({"a.txt": "again\n"})  # the next write replaces it whole
    assert read_input(out / "a.txt") == b"again\n" and not (out / "b.txt").exists()


@pytest.mark.parametrize("kind", ["file", "directory"])
def test_an_output_stays_locked_at_every_step_across_its_swap(tmp_path, monkeypatch, kind):
    """The identity lock followed the old inode: once the new result was swapped in, a second writer
    reaching NAME by another name (a bind mount) found it unlocked. The new result is locked before."""
    import fcntl

    out = tmp_path / "out"
    if kind == "file":
        prepare_file(out).write("old\n")
    else:
        prepare_dir(out, "learn").write({"a.txt": "old\n"})
    probes = []

    def probe():
        fd = os.open(out, os.O_RDONLY)
        try:
            with pytest.raises(BlockingIOError):
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            probes.append(os.fstat(fd).st_ino)
        finally:
            os.close(fd)

    monkeypatch.setattr(outputs, "_step", probe)
    if kind == "file":
        prepare_file(out).write("new\n")
    else:
        prepare_dir(out, "learn", force=True).write({"a.txt": "new\n"})
    assert len(set(probes)) == 2  # probed before and after the swap, both locked
    monkeypatch.undo()
    fd = os.open(out, os.O_RDONLY)
    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)  # released with the output
    os.close(fd)
