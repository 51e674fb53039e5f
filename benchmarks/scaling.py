"""How learning scales with the length and the number of demonstrations (issue 16).

Cases, each `concretize learn --method ss` on a trace directory built from the pools
under benchmarks/data/scaling (teacher plans optimal in M*, made by `--make-traces`):

- `goals-K`: IPC Rovers instance 5 (pfile5) with its last K goals, one trace (K = 3..7:
  9, 12, 15, 19 and 22 steps), Rovers without `calibrated`;
- `traces-N`: N generated Rovers problems whose teacher plans have 9-10 steps (N = 1, 2, 4, 8);
- `btraces-N`: the same problems with the builtin planner's optimal plans as the teacher's
  (the issue's 8 traces were these; 5 of the 8 plans differ from Fast Downward's);
- `rovers-I`: IPC Rovers instance I, one trace (the series): with all its goals, or, when
  Fast Downward found no optimal plan for them within TEACHER_LIMIT while the pool was
  made, with its last K goals for the largest K it solved within SUFFIX_LIMIT
  (`series.json` in the pool says which);
- `satellite-I`: the same for IPC Satellite without `calibrated` (the other domain);
- `gripper-I`: IPC Gripper instance I (I = 1..3: 4, 6, 8 balls; the corpus's files) without
  `carry`, one trace (11, 17, 23 steps).

Each run is a fresh process (`python -m concretize.cli learn`, `--time-limit`, default
600 s), once per C3 planner of `--planners` (builtin, fd, symk, auto; default builtin and
auto). Before a case's runs, its reference is measured: Fast Downward's `astar(lmcut())`
and SymK's `sym_bd()` each solving the case's teacher problems optimally in M* (translation
included, REFERENCE_LIMIT seconds per problem), shown as `ref fd/symk s`; `x ref` is a
run's time over the better of the two. The
table has per run: trace lengths, seconds, the reference and that time over it; models
searched; C3 calls and how they were answered (replayed cached plan / proven task /
split bound / search, of which refutations); the searches the portfolio handed to its
engine (and their seconds in it); the seconds of C3 beyond the replays, of
which on M~ alone (the split bound's M~ searches); the largest single search (seconds);
the states C3's searches expanded (total, and the largest single call); peak memory of
the run and its engine processes (MiB); the candidates, and whether they are the
same as in the case's first run (with `--compare FILE`: as in the run that `--save FILE`
recorded, e.g. with `--src`). A run stopped by its budget shows its time with a `+`
and its candidate count with a `?`, and a line below the table says where it stopped
(the C3 call and its step, how long that step had run, the states it had expanded).
`--keep DIR` keeps each run's output (CASE-PLANNER/manifest.json) there.

The load reference, measured in the same run before the cases and again after them, is Fast
Downward's `astar(lmcut())` solving IPC Rovers instance 5 in the complete model (the
teacher's task for `goals-7`): it tells how loaded the machine was.
`--src DIR` runs the learner of another source tree (e.g. an export of an older commit)
with this script's cases, for before/after figures from one session; fields that tree's
manifest lacks print as `-`. `--versus LABEL=DIR` (repeatable) also runs each planner with the
learner of DIR, right after the run of this tree, as planner `PLANNER@LABEL`: before and after
in the same run, case by case.

Run from the repository root, in the project's virtualenv:

    python benchmarks/scaling.py                       # every case, builtin and auto
    python benchmarks/scaling.py goals-7 traces-8      # some cases
    python benchmarks/scaling.py --planners builtin --limit 120
    python benchmarks/scaling.py gripper-3 satellite-7 --planners builtin,fd,symk,auto
    python benchmarks/scaling.py satellite-5 --planners auto --versus main=/tmp/main-export
    python benchmarks/scaling.py --make-traces         # rebuild the pools (Fast Downward, minutes)
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from concretize.planning.fd import FastDownward

ROOT = Path(__file__).resolve().parent.parent
DATA = Path(__file__).resolve().parent / "data"
POOLS = DATA / "scaling"
CORPUS = ROOT / "src" / "concretize" / "data" / "ipc"  # the IPC corpus (read as files: --src may name another tree)

# The corpus renames IPC files by size (src/concretize/data/ipc/SOURCES.md); these are the originals.
ROVERS_CORPUS = {1: "p02.pddl", 2: "p01.pddl", 3: "p03.pddl", 4: "p04.pddl"}
SATELLITE_CORPUS = {1: "p01.pddl", 2: "p02.pddl", 3: "p03.pddl", 4: "p04.pddl", 5: "p06.pddl", 6: "p05.pddl"}
GENERATED_SEED = 16  # evaluation.generators.problem_stream("rovers", 16)
GENERATED_STEPS = (9, 10)
TEACHER_LIMIT = 600.0  # seconds of Fast Downward for a teacher plan with all of an instance's goals
SUFFIX_LIMIT = 120.0  # ... and for one with its last K goals, when all of them were too many

GOALS = [f"goals-{k}" for k in range(3, 8)]
TRACES = [f"traces-{n}" for n in (1, 2, 4, 8)]
BTRACES = [f"btraces-{n}" for n in (1, 2, 4, 8)]
SERIES = [f"rovers-{i}" for i in range(1, 11)] + [f"satellite-{i}" for i in range(1, 11)]
GRIPPER = [f"gripper-{i}" for i in range(1, 4)]
CASES = GOALS + TRACES + BTRACES + SERIES + GRIPPER
REMOVED = {"rovers": "calibrated", "satellite": "calibrated", "gripper": "carry"}
REFERENCE_LIMIT = 60.0  # seconds each reference engine gets per teacher problem

HEADER = (
    "case",
    "planner",
    "steps",
    "s",
    "ref fd/symk s",
    "x ref",
    "models",
    "C3",
    "cache/proven/split/search(refuted)",
    "to engine (s)",
    "C3 s",
    "M~ s",
    "max call s",
    "expanded (max)",
    "MiB",
    "cands",
    "same",
)


def pool_of(case: str) -> tuple[Path, list[str]]:
    """The pool directory of a case and the names of its traces there."""
    kind, number = case.rsplit("-", 1)
    n = int(number)
    if kind == "goals":
        return POOLS / "rovers", [f"pfile5-last{n}"]
    if kind in ("traces", "btraces"):
        index = json.loads((POOLS / "rovers" / "generated.json").read_text())
        return POOLS / ("rovers" if kind == "traces" else "rovers-builtin"), index["names"][:n]
    if kind in ("rovers", "satellite"):
        series = json.loads((POOLS / kind / "series.json").read_text())
        return POOLS / kind, [series.get(f"pfile{n}", f"pfile{n}")]
    if kind == "gripper":
        return POOLS / kind, [f"p0{n}"]
    raise SystemExit(f"unknown case '{case}' (choose from: {', '.join(CASES)})")


def missing(case: str) -> str | None:
    """Why a case has no trace in its pool (no optimal teacher plan was found), or None."""
    pool, names = pool_of(case)
    notes = json.loads((pool / "teacher.json").read_text())
    for name in names:
        if not (pool / f"{name}.plan").exists():
            return notes.get(name, {}).get("status", "no trace in the pool")
    return None


def trace_dir(case: str, into: Path) -> list[int]:
    """Copy the case's traces (and M~) into `into`; returns the trace lengths."""
    pool, names = pool_of(case)
    shutil.copy(pool / "domain.pddl", into / "domain.pddl")
    steps = []
    for name in names:
        shutil.copy(pool / f"{name}.pddl", into / f"{name}.pddl")
        shutil.copy(pool / f"{name}.plan", into / f"{name}.plan")
        text = (pool / f"{name}.plan").read_text().splitlines()
        steps.append(sum(1 for line in text if line.strip().startswith("(")))
    return steps


def run_learn(traces: Path, out: Path, planner: str, limit: float, src: Path | None) -> tuple[dict, float, float]:
    """One learning run in a fresh process: (manifest, wall seconds, peak MiB of it and its children)."""
    env = dict(os.environ)
    if src is not None:
        env["PYTHONPATH"] = str(src / "src")
    cmd = [sys.executable, "-m", "concretize.cli", "learn", "--traces", str(traces), "--out", str(out)]
    cmd += ["--method", "ss", "--planner", planner, "--time-limit", str(limit)]
    # A wrapper process, so that the peak memory of this run alone (and of the Fast
    # Downward processes it waits for) is its children's maximum resident size.
    wrapper = (
        "import resource, subprocess, sys; subprocess.run(sys.argv[1:], stdout=subprocess.DEVNULL, "
        "stderr=subprocess.DEVNULL); print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)"
    )
    start = time.perf_counter()
    proc = subprocess.run([sys.executable, "-c", wrapper, *cmd], env=env, capture_output=True, text=True)
    seconds = time.perf_counter() - start
    peak = int(proc.stdout.strip() or 0) / 1024
    manifest = out / "manifest.json"
    if not manifest.exists():
        raise SystemExit(f"learn wrote no manifest for {traces}: {proc.stderr.strip()[-500:]}")
    return json.loads(manifest.read_text()), seconds, peak


def case_reference(case: str) -> tuple[float | None, float | None]:
    """Fast Downward's and SymK's seconds (translation included) solving the case's teacher problems
    optimally in M*, each problem within REFERENCE_LIMIT (None: some problem was not solved).

    The pools' problems are M*'s: the removed predicates have no atom in their initial states.

    SymK runs as its wheel ships it (its own CUDD tables of 16 million entries: planning/cudd_tables.py).
    """
    from concretize.planning.backends import EnginePlanner, Instance, make_planner
    from concretize.planning.fd import SymK
    from concretize.planning.outcome import Budget
    from concretize.strips.pddl_io import parse_domain, parse_problem

    pool, names = pool_of(case)
    domain = parse_domain(CORPUS / pool.name.split("-")[0] / "domain.pddl")
    removed = REMOVED[pool.name.split("-")[0]]
    problems = [parse_problem(pool / f"{name}.pddl", domain) for name in names]
    assert not any(a.predicate == removed for p in problems for a in p.init)
    times: list[float | None] = []
    for engine in ("fd", "symk"):
        planner = make_planner(engine) if engine == "fd" else EnginePlanner(SymK(cudd_nodes=None))
        try:
            total: float | None = 0.0
            for problem in problems:
                start = time.perf_counter()
                outcome = planner.solve(Instance(domain, problem), budget=Budget.within(REFERENCE_LIMIT))
                if outcome.stopped or total is None:
                    total = None
                    continue
                total += time.perf_counter() - start
            times.append(total)
        finally:
            planner.close()
    return times[0], times[1]


def reference_seconds() -> float:
    """Fast Downward solving IPC Rovers instance 5 in M* (translate + search), best of 2."""
    from concretize.planning.fd import FastDownward
    from concretize.strips.pddl_io import parse_domain, parse_problem

    domain = parse_domain(CORPUS / "rovers" / "domain.pddl")
    problem = parse_problem(DATA / "ipc" / "rovers" / "pfile5.pddl", domain)
    fd = FastDownward()
    try:
        best = float("inf")
        for _ in range(2):
            start = time.perf_counter()
            fd.solve(domain, problem)
            best = min(best, time.perf_counter() - start)
        return best
    finally:
        fd.close()


def _get(d: dict, *path, default="-"):
    for p in path:
        if not isinstance(d, dict) or p not in d:
            return default
        d = d[p]
    return d


def row(case: str, planner: str, steps: list[int], manifest: dict, peak: float, refs: tuple, first):
    """One table row, and the run's candidate set (to compare with the case's first run).

    `refs` is the case's reference, (Fast Downward's, SymK's) seconds for the teacher's problems
    in M*; `x ref` is the run's time over the better of the two (the issue's target: at most 10).

    `C3 s` is all the time C3 took beyond replaying cached plans (searches, M~ bounds, the
    old distance oracle); `M~ s` the part spent on M~ alone (the split bound's M~ searches,
    or the old oracle). A manifest without the C3 breakdown (an older tree) shows what it has.
    """
    s = manifest["stats"]
    cands = frozenset(frozenset(json.dumps(e, sort_keys=True) for e in c["edits"]) for c in manifest["candidates"])
    complete = s.get("complete", False)
    phases = s.get("phases", {})
    c3 = s.get("c3")
    if c3:
        how = f"{s['c3_cache_hits']}/{c3['proven_tasks']}/{c3['split_bound']}/{c3['searches']}({c3['refuted']})"
        c3_seconds = f"{phases.get('c3_search', 0) + phases.get('c3_m_tilde', 0):.1f}"
        m_tilde = f"{c3['m_tilde_seconds']:.1f}"
        max_call = f"{c3['max_search_seconds']:.1f}"
        expanded = f"{c3['expanded']} ({c3['max_expanded']})"
    else:
        how, c3_seconds, max_call, expanded = f"{s['c3_cache_hits']}/-/-/-", "-", "-", "-"
        m_tilde = f"{phases['c3_oracle']:.1f}" if "c3_oracle" in phases else "-"
    seconds = s["seconds"]
    known = [r for r in refs if r is not None]
    ref = min(known) if known else None
    ratio = "-" if ref is None else f"{seconds / ref:.1f}{'' if complete else '+'}"
    engine = f"{c3.get('handed_over', 0)} ({c3.get('engine_seconds', 0.0):.1f})" if c3 else "-"
    cells = (
        case,
        planner,
        "+".join(map(str, steps)) if len(steps) <= 2 else f"{len(steps)}x{min(steps)}-{max(steps)}",
        f"{seconds:.1f}" if complete else f"{seconds:.0f}+",
        "/".join("-" if r is None else f"{r:.2f}" for r in refs),
        ratio,
        str(s["models_searched"]),
        str(s["c3_calls"]),
        how,
        engine,
        c3_seconds,
        m_tilde,
        max_call,
        expanded,
        f"{max(peak, s.get('peak_memory_mib', 0)):.0f}",
        str(len(cands)) if complete else f"{len(cands)}?",
        "" if first is None else ("yes" if cands == first else "NO"),
    )
    return cells, cands


def stop_note(case: str, planner: str, manifest: dict, peak: float = 0.0) -> str | None:
    """Where a run stopped by its budget, or None for a complete run (`peak`: the run's MiB, with its children)."""
    s = manifest["stats"]
    if s.get("complete", False):
        return None
    note = f"{case}/{planner} stopped: {s.get('stop_reason')}"
    c3 = s.get("c3") or {}
    if c3.get("stopped_in"):
        note += f"; in C3 call {c3['stopped_call']}, {c3['stopped_in']}, after {c3['stopped_seconds']:.0f} s"
        if c3.get("stopped_expanded") is not None:
            note += f" and at least {c3['stopped_expanded']} expansions"
    elif c3:
        note += "; outside a C3 call"
    models = s.get("models_searched")
    return note + f" ({models} models searched, peak {max(peak, s.get('peak_memory_mib', 0)):.0f} MiB)"


def table(rows: list[tuple[str, ...]]) -> str:
    widths = [max(len(r[i]) for r in (HEADER, *rows)) for i in range(len(HEADER))]

    def line(cells) -> str:
        return "| " + " | ".join(c.ljust(w) for c, w in zip(cells, widths, strict=True)) + " |"

    return "\n".join([line(HEADER), "|" + "|".join("-" * (w + 2) for w in widths) + "|", *map(line, rows)])


def run(
    cases: list[str],
    planners: list[str],
    limit: float,
    src: Path | None,
    save: Path | None,
    compare: Path | None,
    keep: Path | None = None,
    versus: dict[str, Path] | None = None,
):
    trees = [("", src), *(versus or {}).items()]
    runs = [(f"{p}@{label}" if label else p, p, tree) for p in planners for label, tree in trees]
    ref_before = reference_seconds()
    print(f"reference (FD astar(lmcut()) on Rovers instance 5 in M*): {ref_before:.2f} s", file=sys.stderr)
    rows, skipped, found, stops = [], [], {}, []
    earlier = json.loads(compare.read_text()) if compare is not None else {}
    with tempfile.TemporaryDirectory(prefix="concretize-scaling-") as tmp:
        for case in cases:
            why = missing(case)
            if why is not None:
                skipped.append(f"{case}: {why}")
                continue
            traces = Path(tmp) / case
            traces.mkdir()
            steps = trace_dir(case, traces)
            refs = case_reference(case)
            first = None
            for planner, name, tree in runs:
                out = Path(tmp) / f"{case}-{planner}"
                manifest, _, peak = run_learn(traces, out, name, limit, tree)
                if f"{case}/{planner}" in earlier:
                    first = frozenset(frozenset(c) for c in earlier[f"{case}/{planner}"])
                cells, cands = row(case, planner, steps, manifest, peak, refs, first)
                first = cands if first is None else first
                found[f"{case}/{planner}"] = sorted(sorted(c) for c in cands)
                rows.append(cells)
                print("  " + " | ".join(cells), file=sys.stderr, flush=True)
                note = stop_note(case, planner, manifest, peak)
                if note is not None:
                    stops.append(note)
                    print("  " + note, file=sys.stderr, flush=True)
                if keep is not None:
                    shutil.copytree(out, keep / out.name, dirs_exist_ok=True)
    ref_after = reference_seconds()
    if save is not None:
        save.write_text(json.dumps(found, indent=1) + "\n")
    print(table(rows))
    print()
    print(f"load reference (FD on Rovers 5 in M*): {ref_before:.2f} s before the cases, {ref_after:.2f} s after")
    for line in stops:
        print(line)
    for line in skipped:
        print(f"not run: {line}")


# --- making the pools -------------------------------------------------------------


class _Pool:
    """A trace pool being made: teacher plans by Fast Downward, projected onto M~."""

    def __init__(self, name: str, removed: frozenset[str], fd: FastDownward) -> None:
        from concretize.strips.pddl_io import parse_domain
        from concretize.traces.projection import project_domain

        self.name, self.removed, self.fd = name, removed, fd
        self.domain = parse_domain(CORPUS / name / "domain.pddl")
        self.incomplete = project_domain(self.domain, removed)
        self.notes: dict[str, dict] = {}
        self.traces: list = []

    def add(self, name: str, problem, limit: float) -> bool:
        """Solve `problem` in M* within `limit` seconds; on success add its trace."""
        from concretize.planning.outcome import Budget
        from concretize.strips.plans import Plan
        from concretize.traces.projection import project_problem
        from concretize.traces.teacher import make_trace

        start = time.perf_counter()
        result = self.fd.solve(self.domain, problem, budget=Budget.within(limit))
        if result.steps is None:
            note = {"status": f"no optimal plan from Fast Downward ({result.detail or result.status.value})"}
        else:
            note = {"status": "ok", "cost": result.cost, "fd_seconds": round(time.perf_counter() - start, 1)}
            projected = project_problem(problem, self.removed)
            self.traces.append(make_trace(name, self.incomplete, projected, Plan(result.steps)))
        self.notes[name] = note
        print(f"{self.name}/{name}: {note}", file=sys.stderr, flush=True)
        return note["status"] == "ok"

    def write(self, used: set[str], **extra) -> None:
        """Write the traces named in `used` (the notes keep every attempt) and the `extra` JSON files."""
        from concretize.traces.teacher import write_trace_dir

        target = POOLS / self.name
        if target.exists():
            shutil.rmtree(target)
        write_trace_dir(target, self.incomplete, [t for t in self.traces if t.name in used])
        (target / ".concretize.json").unlink()  # data of the repository: no output marker
        (target / "teacher.json").write_text(json.dumps(self.notes, indent=1) + "\n")
        for file, value in extra.items():
            (target / f"{file}.json").write_text(json.dumps(value, indent=1) + "\n")


def make_traces() -> None:
    """Rebuild the pools: every IPC instance of the series, pfile5's goal suffixes, the generated problems."""
    from concretize.evaluation.generators import problem_stream
    from concretize.planning.backends import BuiltinPlanner, Instance
    from concretize.planning.fd import FastDownward
    from concretize.strips.pddl_io import parse_problem
    from concretize.traces.projection import check_removable, project_problem

    fd = FastDownward()
    for name in ("rovers", "satellite"):
        pool = _Pool(name, frozenset({"calibrated"}), fd)
        corpus = ROVERS_CORPUS if name == "rovers" else SATELLITE_CORPUS
        instances = []
        for i in range(1, 11):
            path = CORPUS / name / corpus[i] if i in corpus else DATA / "ipc" / name / f"pfile{i}.pddl"
            instances.append((f"pfile{i}", parse_problem(path, pool.domain)))
        check_removable(pool.domain, pool.removed, instances)
        series = {}
        for file, problem in instances:
            if pool.add(file, problem, TEACHER_LIMIT):
                continue
            for k in range(1, len(problem.goal)):
                if not pool.add(f"{file}-last{k}", replace(problem, goal=problem.goal[-k:]), SUFFIX_LIMIT):
                    break
                series[file] = f"{file}-last{k}"
        used = {series.get(file, file) for file, _ in instances}
        if name == "satellite":
            pool.write(used, series=series)
            continue
        five = dict(instances)["pfile5"]
        for k in range(3, 8):
            pool.add(f"pfile5-last{k}", replace(five, goal=five.goal[-k:]), TEACHER_LIMIT)
            used.add(f"pfile5-last{k}")
        generated = []
        planner = BuiltinPlanner()
        for _, p in problem_stream("rovers", GENERATED_SEED):
            plan = planner.solve(Instance(pool.domain, p)).answer()
            if plan is None or len(plan.steps) not in GENERATED_STEPS:
                continue
            tilde = planner.solve(Instance(pool.incomplete, project_problem(p, pool.removed))).answer()
            if tilde is None or tilde.cost >= plan.cost:
                continue  # M~ explains it already: no information about the removed predicate
            if pool.add(f"gen-{p.name}", p, TEACHER_LIMIT):
                generated.append(f"gen-{p.name}")
            if len(generated) == 8:
                break
        pool.write(used | set(generated), series=series, generated={"names": generated})
    builtin_teacher_pool()
    gripper_pool(fd)
    fd.close()


def gripper_pool(fd: FastDownward) -> None:
    """gripper/: the corpus's IPC Gripper instances 1-3 (4, 6, 8 balls) without `carry`."""
    from concretize.strips.pddl_io import parse_problem

    pool = _Pool("gripper", frozenset({"carry"}), fd)
    for i in range(1, 4):
        pool.add(f"p0{i}", parse_problem(CORPUS / "gripper" / f"p0{i}.pddl", pool.domain), TEACHER_LIMIT)
    pool.write({f"p0{i}" for i in range(1, 4)})


def builtin_teacher_pool() -> None:
    """rovers-builtin/: the generated problems of rovers/ with the builtin planner's optimal plans as the teacher's."""
    from concretize.planning.backends import BuiltinPlanner
    from concretize.strips.pddl_io import parse_domain, parse_problem
    from concretize.traces.teacher import teacher_traces, write_trace_dir

    domain = parse_domain(CORPUS / "rovers" / "domain.pddl")
    names = json.loads((POOLS / "rovers" / "generated.json").read_text())["names"]
    problems = [(name, parse_problem(POOLS / "rovers" / f"{name}.pddl", domain)) for name in names]
    incomplete, traces = teacher_traces(domain, frozenset({"calibrated"}), problems, BuiltinPlanner())
    target = POOLS / "rovers-builtin"
    if target.exists():
        shutil.rmtree(target)
    write_trace_dir(target, incomplete, traces)
    (target / ".concretize.json").unlink()  # data of the repository, like the other pools: no output marker
    notes = {t.name: {"status": "ok", "cost": t.cost, "teacher": "builtin"} for t in traces}
    (target / "teacher.json").write_text(json.dumps(notes, indent=1) + "\n")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("cases", nargs="*", help=f"cases to run (default all: {', '.join(CASES)})")
    parser.add_argument(
        "--planners",
        default="builtin,auto",
        help="comma-separated C3 planners: builtin, fd, symk, auto (default builtin,auto)",
    )
    parser.add_argument("--limit", type=float, default=600.0, help="time limit of each run in seconds (default 600)")
    parser.add_argument("--src", type=Path, help="run the learner of this source tree (its src/ on PYTHONPATH)")
    parser.add_argument(
        "--versus",
        action="append",
        default=[],
        metavar="LABEL=DIR",
        help="also run each planner with the learner of source tree DIR, as PLANNER@LABEL (repeatable)",
    )
    parser.add_argument("--save", type=Path, help="write each run's candidate set to this JSON file")
    parser.add_argument(
        "--compare", type=Path, help="`same` compares with the candidate sets a `--save` file holds for the run"
    )
    parser.add_argument("--keep", type=Path, help="keep each run's output directory (CASE-PLANNER) in this directory")
    parser.add_argument("--make-traces", action="store_true", help="rebuild the trace pools, then stop")
    args = parser.parse_args()
    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
    if args.make_traces:
        make_traces()
        return
    if args.keep is not None:
        args.keep.mkdir(parents=True, exist_ok=True)
    versus = dict(v.split("=", 1) for v in args.versus)
    trees = {label: Path(tree) for label, tree in versus.items()}
    run(args.cases or CASES, args.planners.split(","), args.limit, args.src, args.save, args.compare, args.keep, trees)


if __name__ == "__main__":
    main()
