"""A hostile pass over every command, the data-lost and streams part of issue 25 (not a unit test).

Each scenario runs the command line in a process of its own, in a fresh directory, and is
classified by what a user would see:

  clear      exit 2 with one line `concretize: error: ...` (progress and warnings aside)
  correct    the expected success, and what it wrote checks out
  traceback  a Python traceback, `Exception ignored`, or an exit code the tool never gives
  hang       still running at the scenario's timeout (killed)
  lost       a file lost, overwritten or corrupted, or a result missing or not readable back
  wrong      a success where an error was due, an error where a success was, or an unclear error

The scenarios: real mount points (a tmpfs, bind mounts of directories and of files, a full
and a read-only tmpfs) in a user and mount namespace of their own (`unshare -rm`; skipped
where it cannot be made), links (hard, symbolic, dangling, to an input), signals in pairs and
threes, closed and full standard streams and ASCII-only ones, FIFOs and devices as every
input, odd names (newlines, non-UTF-8 bytes, too long), the environment (the kill-test
variable, MPLBACKEND, TMPDIR), and killed writes followed by the next run.

    python benchmarks/hostile.py             # all (about 5 minutes on one core)
    python benchmarks/hostile.py --only sig  # the scenarios whose name starts so
    python benchmarks/hostile.py --list
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import shutil
import stat
import subprocess
import sys
import tempfile
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
TESTS = ROOT / "tests"
PY = sys.executable
CLI = f"{shlex.quote(PY)} -m concretize.cli"
CLI_INT = f"{shlex.quote(PY)} -c " + shlex.quote(
    "import runpy, signal, sys; signal.signal(signal.SIGINT, signal.default_int_handler); "
    "sys.argv[0] = 'concretize'; runpy.run_module('concretize.cli', run_name='__main__')"
)  # the command line with SIGINT as a terminal gives it (what a background job of sh has ignored)
CODES = {0, 1, 2, 3, 4, 5, 129, 130, 143}  # what the tool exits with (2: bad input, 3: partial, 128+N: a signal)
NAMESPACE = shutil.which("unshare") is not None and subprocess.run(
    ["unshare", "-rm", "true"], capture_output=True
).returncode == 0


@dataclass
class Scenario:
    name: str
    shell: str  # run by sh in the scenario's directory; {c} is the command line, {b} the shared fixtures
    expect: str = "any"  # "ok" (exit 0, 1 or 3), "error" (a clear exit 2), "signal" (128+N), "any"
    check: Callable[[Path, subprocess.CompletedProcess], str | None] | None = None  # -> what was lost
    setup: Callable[[Path], None] | None = None
    namespace: bool = False
    timeout: float = 90
    stream_checked: bool = True  # False when stderr is not captured (closed, full): the message is not seen


def _error_lines(err: str) -> list[str]:
    noise = ("models ", "concretize: warning:", "suggest: ", "running on ", "[", "concretize: writing the partial",
             "default plan: ", "paper worlds: ", "noise (before the search): ")  # progress lines of plan and learn
    return [line for line in err.splitlines() if line.strip() and not line.lstrip("\r\x1b[K").startswith(noise)]


def classify(s: Scenario, run: subprocess.CompletedProcess | None, work: Path) -> tuple[str, str]:
    if run is None:
        return "hang", f"still running after {s.timeout:g} s"
    err = run.stderr
    if "Traceback" in err or "Exception ignored" in err or run.returncode not in CODES:
        return "traceback", f"exit {run.returncode}: {err.strip()[-300:]}"
    if s.check is not None:
        try:
            lost = s.check(work, run)
        except Exception as exc:
            lost = f"the check failed: {type(exc).__name__}: {exc}"
        if lost:
            return "lost", lost
    if run.returncode == 2:
        lines = _error_lines(err)
        if s.stream_checked and not (len(lines) == 1 and lines[0].startswith("concretize: error: ")):
            return "wrong", f"unclear error: {err.strip()[-300:]}"
        if s.expect in ("ok", "signal"):
            return "wrong", f"an error where a success was due: {err.strip()[-200:]}"
        return "clear", lines[0] if lines else "(stderr not seen)"
    if s.expect == "error":
        return "wrong", f"exit {run.returncode} where an error was due: {run.stdout.strip()[-200:]}"
    if s.expect == "signal" and run.returncode < 128:
        return "wrong", f"exit {run.returncode} where a signal's code was due"
    return "correct", f"exit {run.returncode}"


def run_one(s: Scenario, base: Path, work: Path) -> tuple[str, str]:
    work.mkdir(parents=True)
    if s.setup is not None:
        s.setup(work)
    script = s.shell.format(c=CLI, ci=CLI_INT, b=shlex.quote(str(base)), py=shlex.quote(PY))
    argv = ["unshare", "-rm", "sh", "-c", script] if s.namespace else ["sh", "-c", script]
    env = {**os.environ, "PYTHONHASHSEED": "0", "PYTHONPATH": str(ROOT / "src")}
    try:
        run = subprocess.run(argv, cwd=work, capture_output=True, timeout=s.timeout, env=env)
    except subprocess.TimeoutExpired:
        return classify(s, None, work)
    text = subprocess.CompletedProcess(run.args, run.returncode, run.stdout.decode(errors="replace"),
                                       run.stderr.decode(errors="replace"))  # fmt: skip
    return classify(s, text, work)


# --- the shared fixtures ------------------------------------------------------------------------


def fixtures(base: Path) -> None:
    """Traces, candidates, a plan, a results file, and the slow searches the signal scenarios stop."""
    from concretize.cli import main
    from concretize.data import data_path
    from concretize.evaluation.configs import configuration, instances
    from concretize.planning.backends import BuiltinPlanner
    from concretize.traces.teacher import teacher_traces, write_trace_dir

    pk = data_path("packing", "domain.pddl")
    shutil.copy(pk, base / "domain.pddl")
    for name in ("paper.pddl", "paper.plan", "train2.pddl"):
        shutil.copy(data_path("packing", name), base / name)
    quiet = open(os.devnull, "w")  # noqa: SIM115 - the fixtures' own output is not of interest
    saved = sys.stdout
    sys.stdout = quiet
    try:
        assert main(["traces", "--domain", str(pk), "--remove", "not_fragile", str(base / "paper.pddl"),
                     str(base / "train2.pddl"), "--out", str(base / "traces")]) == 0  # fmt: skip
        assert main(["learn", "--traces", str(base / "traces"), "--init-facts", "1", "--out", str(base / "cand")]) == 0
        assert main(["plan", "--candidates", str(base / "cand"), "--problem", str(base / "traces" / "paper.pddl"),
                     "--out", str(base / "robust.plan")]) == 0  # fmt: skip
        config = configuration("rovers-cal")
        problems = instances(config, BuiltinPlanner()).traces[:2]
        incomplete, traces = teacher_traces(config.complete, frozenset(config.removed), problems, BuiltinPlanner())
        write_trace_dir(base / "rovers", incomplete, traces)
    finally:
        sys.stdout = saved
    shutil.copy(TESTS / "fixtures" / "bench_results.jsonl", base / "results.jsonl")
    (base / "p4x3.pddl").write_text(
        "(define (problem packing-4x3) (:domain packing)\n"
        "  (:objects vase glass book cup - item box1 box2 box3 - box)\n"
        "  (:init (handempty) (on_shelf vase) (on_shelf glass) (on_shelf book) (on_shelf cup)\n"
        "         (box_empty box1) (box_empty box2) (box_empty box3))\n"
        "  (:goal (and (item_packed vase) (item_packed glass) (item_packed book) (item_packed cup))))\n"
    )


# --- checks ---------------------------------------------------------------------------------------


def _readable_candidates(path: str) -> Callable:
    def check(w: Path, run) -> str | None:
        from concretize.learning.candidates import read_candidates

        if run.returncode in (0, 1, 3, 129, 130, 143):
            try:
                read_candidates(w / path)
            except Exception as exc:
                return f"{path} is not a readable candidate directory after exit {run.returncode}: {exc}"
        return _no_leftovers(w)

    return check


def _no_leftovers(w: Path) -> str | None:
    """No temporary file is left, but the staged parts of a unit whose journal says the next run finishes it."""
    pending = any(p.name.endswith(".unit") for p in w.rglob("*"))
    left = [str(p.relative_to(w)) for p in w.rglob("*") if ".tmp-" in p.name and not pending]
    return f"leftovers of a write: {left}" if left else None


def _unchanged(path: str, content: bytes | None = None) -> Callable:
    """`path` (set up by the scenario) still holds what it held."""

    def check(w: Path, run) -> str | None:
        want = content if content is not None else (w / (path + ".orig")).read_bytes()
        p = w / path
        if not p.exists() or (p.is_file() and p.read_bytes() != want):
            return f"{path} was changed or removed"
        return None

    return check


def _all(*checks: Callable) -> Callable:
    def check(w: Path, run) -> str | None:
        for c in checks:
            lost = c(w, run)
            if lost:
                return lost
        return None

    return check


def _exists(*paths: str) -> Callable:
    def check(w: Path, run) -> str | None:
        if run.returncode in (0, 1, 3):
            missing = [p for p in paths if not (w / p).exists()]
            if missing:
                return f"exit {run.returncode} but {missing} not written"
        return None

    return check


def _plan_pair(plan: str) -> Callable:
    """The plan and its report are one result: the report's plan is the plan."""

    def check(w: Path, run) -> str | None:
        p, r = w / plan, w / (plan + ".json")
        if run.returncode in (0, 3, 130, 143) and not (p.exists() and r.exists()):
            return f"exit {run.returncode} without {plan} and its report"
        if p.exists() and r.exists():
            steps = [line for line in p.read_text().splitlines() if line.startswith("(")]
            if json.loads(r.read_text())["plan"] != steps:
                return f"{plan} and its report disagree"
        return _no_leftovers(w)

    return check


def _mode_is(path: str, mode: int) -> Callable:
    def check(w: Path, run) -> str | None:
        got = stat.S_IMODE(os.stat(w / path).st_mode)
        return None if got == mode else f"{path} is now {oct(got)}, was {oct(mode)}"

    return check


# --- the scenarios --------------------------------------------------------------------------------

TR = "{b}/traces"
CAND = "{b}/cand"
PROB = "{b}/traces/paper.pddl"
DOM = "{b}/domain.pddl"

# Each command once, writing OUT (a file or a directory), quick on the fixtures.
FILE_OUT = {
    "solve": "{c} solve {b}/domain.pddl {b}/paper.pddl --out OUT",
    "plan": "{c} plan --candidates {b}/cand --problem {b}/traces/paper.pddl --out OUT",
    "run": "{c} run --traces {b}/traces --problem {b}/traces/paper.pddl --max-changes 2 --out OUT",
    "show": "{c} show --domain {b}/domain.pddl --problem {b}/paper.pddl --plan {b}/paper.plan --out OUT",
}
DIR_OUT = {
    "remove": "{c} remove --predicates not_fragile {b}/domain.pddl {b}/paper.pddl --out OUT",
    "traces": "{c} traces --domain {b}/domain.pddl --remove not_fragile {b}/paper.pddl --out OUT",
    "learn": "{c} learn --traces {b}/traces --max-changes 2 --out OUT",
    "compile": "{c} compile --candidates {b}/cand --problem {b}/traces/paper.pddl --threshold 0.5 --out OUT",
    "suggest": "{c} suggest --candidates {b}/cand --generate packing --count 2 --out OUT",
    "report": "{c} report {b}/results.jsonl --out OUT",
}
QUIET = {  # commands that only read (their stdout is their result)
    "check": "{c} check {b}/domain.pddl {b}/paper.pddl --plan {b}/paper.plan",
    "evaluate": "{c} evaluate --true-domain {b}/domain.pddl --problem {b}/paper.pddl --plan {b}/paper.plan",
    "compare": "{c} compare --true-domain {b}/domain.pddl --candidates {b}/cand",
    "suggest-rank": "{c} suggest --candidates {b}/cand --problems {b}/traces/paper.pddl {b}/traces/train2.pddl",
}
LEARN_RESULT = {"learn", "traces", "remove", "compile", "suggest"}


def _dir_check(cmd: str, out: str) -> Callable:
    if cmd == "learn":
        return _readable_candidates(out)
    return _all(_exists(out), lambda w, r: _no_leftovers(w))


def _file_check(cmd: str, out: str) -> Callable:
    if cmd in ("plan", "run"):
        return _all(_exists(out), _plan_pair(out))
    if cmd == "show":
        stem = out.removesuffix(".png")
        return _all(_exists(stem + ".png", stem + ".gif"), lambda w, r: _no_leftovers(w))
    return _all(_exists(out), lambda w, r: _no_leftovers(w))


def _file_name(cmd: str) -> str:
    return {"show": "x.png"}.get(cmd, "x.plan")


def scenarios() -> list[Scenario]:
    out: list[Scenario] = []
    add = out.append

    # mount points: a tmpfs as the output directory, a bind mount of a directory holding an earlier
    # result, a bind-mounted file, a full tmpfs, a read-only one. The mounts vanish with the namespace:
    # what the checks read is copied out to seen/ before it ends.
    for cmd, line in DIR_OUT.items():
        force = "" if cmd == "report" else " --force"
        add(Scenario(f"mount-tmpfs-{cmd}", "mkdir m && mount -t tmpfs tmpfs m && " + line.replace("OUT", "m") +
                     _seen("m"), "ok", _dir_check(cmd, "seen/m"), namespace=True))  # fmt: skip
        again = line.replace("OUT", "bound") + force
        add(Scenario(f"mount-bind-again-{cmd}", f"mkdir src bound && {line.replace('OUT', 'src')} >/dev/null && "
                     f"mount --bind src bound && {again}" + _seen("bound"), "ok", _dir_check(cmd, "seen/bound"),
                     namespace=True))  # fmt: skip
        add(Scenario(f"mount-full-{cmd}", "mkdir m && mount -t tmpfs -o size=256k tmpfs m && "
                     "dd if=/dev/zero of=m/filler bs=4k 2>/dev/null; " + line.replace("OUT", "m/out") + _seen("m"),
                     "error", lambda w, r: None if not (w / "seen" / "m" / "out").exists() else
                     "m/out written on a full disk", namespace=True))  # fmt: skip
        add(Scenario(f"mount-readonly-{cmd}", "mkdir m && mount -t tmpfs -o ro tmpfs m && " +
                     line.replace("OUT", "m/out"), "error", namespace=True))  # fmt: skip
    for cmd, line in FILE_OUT.items():
        name = _file_name(cmd)
        stem = name.removesuffix(".png")
        kept = f"{stem}.png {stem}.gif" if cmd == "show" else f"{name} {name}.json" if cmd in ("plan", "run") else name
        add(Scenario(f"mount-bind-file-{cmd}", f"echo old > {name} && echo other > other && mount --bind other "
                     f"{name} && " + line.replace("OUT", name) + _seen(kept), "ok",
                     _file_check(cmd, f"seen/{name}"), namespace=True))  # fmt: skip
        add(Scenario(f"mount-tmpfs-parent-{cmd}", "mkdir m && mount -t tmpfs tmpfs m && " +
                     line.replace("OUT", f"m/{name}") + _seen("m"), "ok", _file_check(cmd, f"seen/m/{name}"),
                     namespace=True))  # fmt: skip

    # links
    for cmd, line in FILE_OUT.items():
        name = _file_name(cmd)
        add(Scenario(f"link-mode-0600-{cmd}", f"echo old > {name} && chmod 600 {name} && " + line.replace("OUT", name),
                     "ok", _all(_file_check(cmd, name), _mode_is(name, 0o600))))  # fmt: skip
        add(Scenario(f"link-hard-{cmd}", f"echo old > {name} && cp {name} keep.orig && chmod 640 {name} && ln {name} "
                     "keep && " + line.replace("OUT", name), "ok",
                     _all(_file_check(cmd, name), _unchanged("keep"), _mode_is(name, 0o640))))  # fmt: skip
        add(Scenario(f"link-symlink-{cmd}", f"mkdir real && echo old > real/{name} && ln -s real/{name} {name} && " +
                     line.replace("OUT", name), "ok",
                     lambda w, r, n=name: None if (w / n).is_symlink() else f"{n} is no longer a symbolic link"))
        add(Scenario(f"link-dangling-{cmd}", f"ln -s nowhere/{name} {name} && " + line.replace("OUT", name), "error",
                     lambda w, r: "nowhere was created" if (w / "nowhere").exists() else None))  # fmt: skip
        add(Scenario(f"link-loop-{cmd}", f"ln -s {name} {name} && " + line.replace("OUT", name), "error"))
    for cmd, line in DIR_OUT.items():
        add(Scenario(f"link-dir-symlink-{cmd}", "mkdir real && ln -s real out && " + line.replace("OUT", "out"), "ok",
                     _dir_check(cmd, "out")))  # fmt: skip
        force = "" if cmd == "report" else " --force"
        add(Scenario(f"link-dir-mode-{cmd}", f"{line.replace('OUT', 'out')} >/dev/null && chmod 700 out && "
                     f"{line.replace('OUT', 'out')}{force}", "ok", _mode_is("out", 0o700)))  # fmt: skip
    add(Scenario("link-hard-of-input-solve", "cp {b}/paper.pddl p.pddl && cp p.pddl q.pddl.orig && ln p.pddl q.pddl && "
                 "{c} solve {b}/domain.pddl p.pddl --out q.pddl", "error", _unchanged("q.pddl")))  # fmt: skip
    add(Scenario("link-hard-results-two-benches", ": > r.jsonl && ln r.jsonl r2.jsonl && "
                 "({c} bench --suite quick --only packing-box --methods os --results r.jsonl > a.txt 2>&1 & "
                 "sleep 0.8; {c} bench --suite quick --only packing-box --methods os --results r2.jsonl; "
                 "rc=$?; wait; exit $rc)", "error",
                 lambda w, r: None if len((w / "r.jsonl").read_text().splitlines()) <= 1 else "a pair appended twice",
                 timeout=180))  # fmt: skip

    # signals in pairs (Ctrl-C twice) and threes: the partial result is written (pairs) or the old kept
    slow = {
        "learn": ("{c} learn --traces {b}/rovers --method bf --out out", "models searched",
                  _readable_candidates("out")),
        "plan": ("{c} plan --candidates {b}/cand --problem {b}/p4x3.pddl --out x.plan", "robust search:",
                 _plan_pair("x.plan")),
        "run": ("{c} run --traces {b}/rovers --method bf --problem {b}/rovers/p01.pddl --out x.plan "
                "--candidates-out out", "models searched", _readable_candidates("out")),
    }  # fmt: skip
    pairs = [("INT", "INT", 0.01), ("INT", "INT", 0.02), ("INT", "INT", 0.04), ("TERM", "TERM", 0.01),
             ("TERM", "INT", 0.02), ("INT", "TERM", 0.03), ("HUP", "INT", 0.02)]  # fmt: skip
    for cmd, (line, ready, check) in slow.items():
        for first, second, gap in pairs:
            add(Scenario(f"sig-pair-{cmd}-{first}-{second}-{int(gap * 1000)}ms",
                         _signalled(line, ready, [first, second], gap), "signal", check, timeout=150))  # fmt: skip
        add(Scenario(f"sig-three-{cmd}", _signalled(line, ready, ["INT", "INT", "INT"], 0.01), "signal",
                     lambda w, r: _no_leftovers(w), timeout=150))  # fmt: skip

    # signals in pairs while the inputs are still read (no partial result yet): the earlier result kept whole
    earlier = {
        "learn": ("{c} learn --traces {b}/traces --out out >/dev/null 2>&1",
                  "{c} learn --traces {b}/rovers --method bf --out out --force", "out", _readable_candidates("out")),
        "plan": ("cp {b}/robust.plan x.plan && cp {b}/robust.plan.json x.plan.json",
                 "{c} plan --candidates {b}/cand --problem {b}/p4x3.pddl --out x.plan", "x.plan", _plan_pair("x.plan")),
        "run": ("{c} learn --traces {b}/traces --out out >/dev/null 2>&1 && cp {b}/robust.plan x.plan && "
                "cp {b}/robust.plan.json x.plan.json", "{c} run --traces {b}/rovers --method bf --problem "
                "{b}/rovers/p01.pddl --out x.plan --candidates-out out --force", "x.plan",
                _all(_readable_candidates("out"), _plan_pair("x.plan"))),
    }  # fmt: skip
    for cmd, (before, line, lock, check) in earlier.items():
        for delay in (0, 0.3):
            add(Scenario(f"sig-early-{cmd}-{int(delay * 1000)}ms", f"{before} || exit 9; " +
                         _signalled_early(line, lock, delay), "signal", check, timeout=150))  # fmt: skip

    # standard streams: closed, full, ASCII-only
    every = {**{k: v.replace("OUT", _file_name(k)) for k, v in FILE_OUT.items()},
             **{k: v.replace("OUT", "out") for k, v in DIR_OUT.items()}, **QUIET}  # fmt: skip
    for cmd, line in every.items():
        written = _file_check(cmd, _file_name(cmd)) if cmd in FILE_OUT else \
            _dir_check(cmd, "out") if cmd in DIR_OUT else None  # fmt: skip
        for kind, redirect, expect in [("stderr-full", "2>/dev/full", "ok"), ("stderr-closed", "2>&-", "ok"),
                                       ("stdout-full", ">/dev/full", "any"), ("both-closed", ">&- 2>&-", "ok"),
                                       ("stdin-closed", "<&-", "ok")]:  # fmt: skip
            check = written
            if kind == "stdout-full":
                check = _all(*(c for c in (written, _stdout_error) if c))
            add(Scenario(f"stream-{kind}-{cmd}", f"{line} {redirect}", expect if cmd not in QUIET or
                         kind != "stdout-full" else "error", check,
                         stream_checked=kind.startswith(("stdout", "stdin"))))  # fmt: skip
        add(Scenario(f"stream-ascii-{cmd}", f"PYTHONIOENCODING=ascii {_non_ascii(line)}", "ok"))

    # FIFOs and devices as inputs
    inputs = {
        "check-domain": "{c} check IN {b}/paper.pddl",
        "check-problem": "{c} check {b}/domain.pddl IN",
        "check-plan": "{c} check {b}/domain.pddl {b}/paper.pddl --plan IN",
        "solve-problem": "{c} solve {b}/domain.pddl IN",
        "traces-problem": "{c} traces --domain {b}/domain.pddl --remove not_fragile IN --out out",
        "learn-domain": "{c} learn --traces {b}/traces --domain IN --out out",
        "plan-problem": "{c} plan --candidates {b}/cand --problem IN --out x.plan",
        "evaluate-plan": "{c} evaluate --true-domain {b}/domain.pddl --problem {b}/paper.pddl --plan IN",
        "show-plan": "{c} show --domain {b}/domain.pddl --problem {b}/paper.pddl --plan IN --out x.png",
        "report-results": "{c} report IN --out rep",
    }
    for name, line in inputs.items():
        add(Scenario(f"input-fifo-{name}", "mkfifo f && " + line.replace("IN", "f"), "error", timeout=30))
        for dev in ("/dev/zero", "/dev/null"):
            add(Scenario(f"input-{dev[5:]}-{name}", line.replace("IN", dev), "error", timeout=30))
    for entry in ("p1.plan", "p1.pddl", "domain.pddl"):
        add(Scenario(f"input-fifo-in-traces-{entry}", "mkdir t && "
                     f"cp {TESTS}/bad_inputs/traces/ok/* t/ && rm t/{entry} && mkfifo t/{entry} && "
                     "{c} learn --traces t --out out", "error", timeout=30))  # fmt: skip
    for entry in ("manifest.json", "candidate_01.pddl", "incomplete.pddl"):
        add(Scenario(f"input-fifo-in-cand-{entry}", f"cp -r {{b}}/cand c && rm c/{entry} && mkfifo c/{entry} && "
                     "{c} plan --candidates c --problem {b}/traces/paper.pddl --out x.plan", "error",
                     timeout=30))  # fmt: skip
    add(Scenario("input-pipe-with-writer", "{c} check {b}/domain.pddl /dev/stdin < {b}/paper.pddl", "ok"))
    add(Scenario("input-process-substitution", "cat {b}/paper.pddl | {c} check {b}/domain.pddl /dev/stdin", "ok"))
    add(Scenario("input-socket", "{py} -c \"import socket; s = socket.socket(socket.AF_UNIX); s.bind('s')\" && "
                 "{c} check {b}/domain.pddl s", "error", timeout=30))  # fmt: skip
    add(Scenario("input-large-file", "truncate -s 70M big.pddl && {c} check {b}/domain.pddl big.pddl", "error"))

    # odd names and places
    for cmd, line in {**FILE_OUT, **DIR_OUT}.items():
        name = _file_name(cmd) if cmd in FILE_OUT else "out"
        add(Scenario(f"name-newline-{cmd}", line.replace("OUT", f"'a\nb-{name}'"), "ok"))
        add(Scenario(f"name-bytes-{cmd}", line.replace("OUT", f"\"$(printf 'caf\\351')-{name}\""), "ok"))
        add(Scenario(f"name-too-long-{cmd}", line.replace("OUT", "x" * 300), "error"))
        add(Scenario(f"name-proc-{cmd}", line.replace("OUT", "/proc/self/concretize-x"), "error"))
        add(Scenario(f"name-in-traces-{cmd}", f"cp -r {TR} t && " + line.replace("OUT", f"t/{name}"), "error",
                     lambda w, r: None if sorted(p.name for p in (w / "t").iterdir() if not p.name.startswith("."))
                     == ["domain.pddl", "paper.pddl", "paper.plan", "train2.pddl", "train2.plan"]
                     else "a file was written into the trace directory"))  # fmt: skip
    add(Scenario("name-dev-stdout-plan", "{c} plan --candidates {b}/cand --problem {b}/traces/paper.pddl "
                 "--out /dev/stdout", "error", lambda w, r: "/dev/stdout.json created" if
                 Path("/dev/stdout.json").exists() else None))  # fmt: skip
    add(Scenario("name-dev-stdout-plan-report", "{c} plan --candidates {b}/cand --problem {b}/traces/paper.pddl "
                 "--out /dev/stdout --report r.json", "ok", _exists("r.json")))  # fmt: skip
    add(Scenario("name-dev-stdout-solve", "{c} solve {b}/domain.pddl {b}/paper.pddl --out /dev/stdout", "ok"))
    add(Scenario("name-dev-full-solve", "{c} solve {b}/domain.pddl {b}/paper.pddl --out /dev/full", "error"))
    for target in ("a user's directory", "a candidate directory", "an existing file"):
        setup = {"a user's directory": "mkdir out && echo mine > out/p01.pddl && cp out/p01.pddl keep.orig",
                 "a candidate directory": "cp -r {b}/cand out && cp out/manifest.json keep.orig",
                 "an existing file": "echo mine > out && cp out keep.orig"}[target]  # fmt: skip
        kept = {"a user's directory": "out/p01.pddl", "a candidate directory": "out/manifest.json",
                "an existing file": "out"}[target]  # fmt: skip
        add(Scenario(f"suggest-out-{target.split()[1]}", f"{setup} && {DIR_OUT['suggest'].replace('OUT', 'out')} "
                     "--force", "error", lambda w, r, k=kept: None if (w / k).read_bytes() ==
                     (w / "keep.orig").read_bytes() else f"{k} overwritten"))  # fmt: skip

    # the environment
    for value in ("abc", "-1", "1e3", "²"):
        add(Scenario(f"env-kill-at-{value}", f"CONCRETIZE_TEST_KILL_AT='{value}' " +
                     DIR_OUT["learn"].replace("OUT", "out"), "error",
                     lambda w, r: "out written" if (w / "out").exists() else None))  # fmt: skip
    for cmd in ("show", "report"):
        line = FILE_OUT.get(cmd, DIR_OUT.get(cmd, "")).replace("OUT", _file_name(cmd) if cmd == "show" else "out")
        add(Scenario(f"env-mplbackend-{cmd}", f"MPLBACKEND=bogus {line}", "ok"))
    add(Scenario("env-mplbackend-demo-visual", "MPLBACKEND=bogus {c} demo --visual --out vis", "ok", timeout=180))
    add(Scenario("env-tmpdir-missing", "TMPDIR=/nonexistent " + DIR_OUT["learn"].replace("OUT", "out"), "ok",
                 _readable_candidates("out")))  # fmt: skip

    # killed writes, then the next run: the old or the new result, never a mix, no leftovers
    for step in range(1, 9):
        add(Scenario(f"kill-plan-step-{step}", "cp {b}/robust.plan x.plan && cp {b}/robust.plan.json x.plan.json && "
                     f"CONCRETIZE_TEST_KILL_AT={step} {FILE_OUT['plan'].replace('OUT', 'x.plan')}; "
                     f"{FILE_OUT['plan'].replace('OUT', 'x.plan')}", "ok", _plan_pair("x.plan")))  # fmt: skip
        add(Scenario(f"kill-learn-step-{step}", f"CONCRETIZE_TEST_KILL_AT={step} "
                     f"{DIR_OUT['learn'].replace('OUT', 'out')}; {DIR_OUT['learn'].replace('OUT', 'out')} --force",
                     "ok", _readable_candidates("out")))  # fmt: skip
    # readers between a kill and the next write: a unit (plan and report, run's candidates and plan) or a
    # mount-point directory killed midway is finished by the reader, or refused; never read as whole
    old_pair = "{c} plan --candidates {b}/cand --problem {b}/traces/train2.pddl --out x.plan >/dev/null"
    reader = "{c} check {b}/traces/domain.pddl {b}/traces/paper.pddl --plan x.plan"
    for step in range(1, 9):
        add(Scenario(f"read-killed-plan-step-{step}", f"{old_pair} && (CONCRETIZE_TEST_KILL_AT={step} "
                     f"{FILE_OUT['plan'].replace('OUT', 'x.plan')}; true) 2>/dev/null; {reader}", "any",
                     _all(_pair_agrees("x.plan"), _no_journal)))  # fmt: skip
    run_unit = ("{c} run --traces {b}/traces --problem {b}/traces/paper.pddl --max-changes 2 --out x.plan "
                "--candidates-out out --force")
    for step in range(1, 13):
        add(Scenario(f"read-killed-run-step-{step}", f"{DIR_OUT['learn'].replace('OUT', 'out')} >/dev/null && "
                     f"{old_pair} && CONCRETIZE_TEST_KILL_AT={step} {run_unit}; "
                     "{c} plan --candidates out --problem {b}/traces/paper.pddl --out y.plan", "any",
                     _all(_candidates_read("out"), _pair_agrees("x.plan"), _no_journal)))  # fmt: skip
    old_m = "{c} learn --traces {b}/traces --max-changes 2 --out m >/dev/null 2>&1"
    new_m = "{c} learn --traces {b}/traces --init-facts 1 --out m --force"
    for step in range(1, 20):  # 7 files: staged at steps 1-9, then the marker, 7 renames, the marker
        add(Scenario(f"read-killed-mount-step-{step}", f"mkdir m && mount -t tmpfs tmpfs m && {old_m} && "
                     f"CONCRETIZE_TEST_KILL_AT={step} {new_m}; "
                     "{c} plan --candidates m --problem {b}/traces/paper.pddl --out y.plan" + _seen("m"), "any",
                     _all(_candidates_read("seen/m"), _not_incomplete("seen/m")), namespace=True))  # fmt: skip
    # two writers of one directory through a bind mount (its identity lock): the second is refused
    first = "{ci} learn --traces {b}/rovers --method bf --out FIRST --force"
    for a, b in (("src", "b"), ("b", "src")):
        add(Scenario(f"lock-bind-two-writers-{a}-first", "mkdir src b && " + DIR_OUT["learn"].replace("OUT", "src") +
                     " >/dev/null && mount --bind src b && (" + first.replace("FIRST", a) + " > o.txt 2>&1 & pid=$!; "
                     f"i=0; while [ ! -e .{a}.lock ] && [ $i -lt 600 ]; do sleep 0.05; i=$((i+1)); done; sleep 0.5; "
                     + DIR_OUT["learn"].replace("OUT", b) + " --force; rc=$?; kill -INT $pid; wait $pid; exit $rc)",
                     "error", namespace=True, timeout=150))  # fmt: skip
    return out


def _pair_agrees(plan: str) -> Callable:
    """After a reader (no writer ran since the kill): the plan and its report are one result. Hidden
    temporary siblings may stay until the next run that writes them (README, Guarantees)."""

    def check(w: Path, run) -> str | None:
        p, r = w / plan, w / (plan + ".json")
        steps = [line for line in p.read_text().splitlines() if line.startswith("(")]
        return None if json.loads(r.read_text())["plan"] == steps else f"{plan} and its report disagree"

    return check


def _candidates_read(path: str) -> Callable:
    def check(w: Path, run) -> str | None:
        from concretize.learning.candidates import read_candidates

        try:
            read_candidates(w / path)
        except Exception as exc:
            return f"{path} is not a readable candidate directory after a reader: {exc}"
        return None

    return check


def _no_journal(w: Path, run) -> str | None:
    left = [str(p.relative_to(w)) for p in w.rglob("*.unit")]
    return f"a unit's journal is left after a reader: {left}" if left else None


def _not_incomplete(path: str) -> Callable:
    def check(w: Path, run) -> str | None:
        from concretize.outputs import incomplete

        return f"{path} is still marked incomplete after a reader" if incomplete(w / path) else None

    return check


def _seen(paths: str) -> str:
    """Shell: copy `paths` to seen/ before the namespace (and its mounts) ends, keeping the exit code."""
    return f"; rc=$?; mkdir -p seen; cp -a {paths} seen/ 2>/dev/null; exit $rc"


def _stdout_error(w: Path, run) -> str | None:
    if run.returncode == 0:
        return "exit 0 although the results printed on a full standard output were lost"
    return None


def _non_ascii(line: str) -> str:
    return line.replace(" OUT", " été-OUT").replace("--out x.plan", "--out été.plan").replace(
        "--out x.png", "--out été.png").replace("--out out", "--out été")  # fmt: skip


def _signalled(line: str, ready: str, sigs: list[str], gap: float) -> str:
    """Start the command, wait until its search is under way (`ready` on its stderr, a progress line) and
    0.2 s more, send the signals `gap` s apart. (A fixed second after the output's lock was, under load,
    still the reading of the inputs, where there is no partial result to write.)"""
    sends = f"; sleep {gap}; ".join(f"kill -{s} $pid" for s in sigs)
    line = line.replace("{c}", "{ci}")  # sh ignores SIGINT in a command started with `&`: {ci} restores it
    wait = f"while ! grep -q {shlex.quote(ready)} e.txt && [ $i -lt 1200 ]; do sleep 0.05; i=$((i+1)); done"
    return f"{line} > o.txt 2> e.txt & pid=$!; i=0; {wait}; sleep 0.2; {sends}; wait $pid; rc=$?; cat e.txt >&2; " \
        "exit $rc"


def _signalled_early(line: str, lock: str, delay: float) -> str:
    """Start the command, wait until its output is locked and `delay` s more, send SIGINT twice 10 ms apart."""
    lockfile = f".{Path(lock).name}.lock"
    line = line.replace("{c}", "{ci}")
    wait = f"while [ ! -e {lockfile} ] && [ $i -lt 1200 ]; do sleep 0.01; i=$((i+1)); done"
    return f"{line} > o.txt 2> e.txt & pid=$!; i=0; {wait}; sleep {delay}; kill -INT $pid; sleep 0.01; " \
        "kill -INT $pid; wait $pid; rc=$?; cat e.txt >&2; exit $rc"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", default="", help="run the scenarios whose name starts with this")
    parser.add_argument("--list", action="store_true", help="list the scenarios and stop")
    parser.add_argument("--keep", action="store_true", help="keep the scenarios' directories")
    args = parser.parse_args()
    chosen = [s for s in scenarios() if s.name.startswith(args.only)]
    if args.list:
        for s in chosen:
            print(s.name)
        print(f"{len(chosen)} scenario(s)")
        return 0
    skipped = [s for s in chosen if s.namespace and not NAMESPACE]
    chosen = [s for s in chosen if s not in skipped]
    root = Path(tempfile.mkdtemp(prefix="concretize-hostile-"))
    base = root / "base"
    base.mkdir()
    start = time.time()
    fixtures(base)
    print(f"fixtures ready in {time.time() - start:.1f} s; {len(chosen)} scenario(s), {len(skipped)} skipped "
          "(no mount namespace)", flush=True)  # fmt: skip
    counts: Counter[str] = Counter()
    bad = []
    for k, s in enumerate(chosen, start=1):
        t = time.time()
        verdict, detail = run_one(s, base, root / f"{k:03d}")
        counts[verdict] += 1
        print(f"{k:3d} {verdict:9s} {time.time() - t:5.1f}s  {s.name}: {detail[:160]!r}", flush=True)
        if verdict not in ("clear", "correct"):
            bad.append((s.name, verdict, detail))
    print(f"\n{len(chosen)} scenarios in {time.time() - start:.0f} s: " +
          ", ".join(f"{counts[v]} {v}" for v in ("clear", "correct", "traceback", "hang", "lost", "wrong")))
    for name, verdict, detail in bad:
        print(f"  {verdict}: {name}: {detail}")
    if not args.keep:
        shutil.rmtree(root, ignore_errors=True)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
