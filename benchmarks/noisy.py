"""Noisy teachers (issue 26): the paper's and the foreign suite's traces made imperfect as people make them.

For each configuration, its clean traces (as `concretize bench` makes them) are learned from
once (SS, the configuration's bounds); then, one kind at a time, one trace is made imperfect:

* `repeat`: one step done twice (the second step of the first trace that has two, as in the
  issue's Rovers case);
* `detour`: after some step, the cheapest detour of 2-4 steps that returns M* to the same
  state (the first position along the traces that has one);
* `swap`: two steps at most 3 apart swapped where M~ cannot tell (every step still applies
  and the end state is the same) but M* no longer runs the trace (the first such pair);
* `wrong`: a trace whose teacher also pursued another problem's goal (another trace's or a
  test problem's): M*'s optimal plan from its start to both goals, shown as a demonstration
  of its own goal (the first such pair where the other goal has only objects of this
  problem and the plan is longer).

Per case: what `learn` reports on the noisy traces with the exact test (the noise findings,
the exit it takes, its time; when the search ends empty, the `why:` lines of the diagnosis),
whether it names the noisy trace and one of the noisy steps; then the relaxation that fits
the kind (`--unjustified 1` for a repeat, `--cut-detours` for a detour, `--reorder 1` for a swap,
`--as-reached 1` for a wrong trace): whether it finds the clean run's candidates
(or a superset), its time, and the robust plans' success in M* on the configuration's first
test problems (the paper's plan: caution 0), against the clean candidates' plans.

    python benchmarks/noisy.py                                   # the default configurations
    python benchmarks/noisy.py rovers-cal gripper-carry --limit 30 --tests 2 --json results/noisy.jsonl

Each case is one JSON line (`--json`); the summary per kind is printed at the end (and by
`--summary FILE` from such a file).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections import deque
from dataclasses import replace
from pathlib import Path

from concretize.api import learn, robust_plan
from concretize.errors import InputError
from concretize.evaluation.configs import configuration, instances
from concretize.learning.diagnosis import why_no_candidate
from concretize.learning.noise import find_noise
from concretize.planning.backends import BuiltinPlanner, Instance
from concretize.planning.execution import execute
from concretize.planning.grounding import ground
from concretize.planning.plan_evaluation import evaluate_plan
from concretize.strips.plans import Plan
from concretize.traces.projection import project_problem
from concretize.traces.teacher import make_trace, teacher_traces

# The rows of both suites whose SS took under 5 s in the full runs (docs/results/table1.csv,
# docs/results/foreign/table1.csv): the benchmark learns from each about 15 times.
DEFAULT = (
    "rovers-cal", "rovers-img", "rovers-rock", "rovers-soil", "miner-bomb", "miner-gold", "miner-laser",
    "packing-box", "packing-fragile", "packing-hold", "rovers-cal-rock", "rovers-cal-soil", "rovers-soil-rock",
    "miner-bomb-gold", "miner-laser-bomb", "miner-laser-gold", "packing-box-fragile", "packing-box-hold-1",
    "packing-box-hold-2", "rovers-cal-soil-rock", "rovers-img-soil-rock", "packing-all-1", "packing-all-2",
    "packing-box-hold-fragile",
    "blocks-hold", "blocks-hold-tower", "gripper-carry", "gripper-carry-one", "ferry-on", "ferry-on-one",
    "logistics-in", "logistics-in-truck", "miconic-board", "miconic-board-up", "driverlog-driving", "driverlog-in",
    "satellite-cal", "satellite-power", "spanner-carry", "spanner-carry-one", "childsnack-kitchen",
    "childsnack-tray", "grid-hold", "grid-hold-door", "doors-unlock", "doors-unlock-short", "rescue-carry",
    "rescue-carry-walls", "blocks-hold-hand", "ferry-on-empty", "driverlog-driving-in", "satellite-cal-power",
    "childsnack-tray-kitchen", "rescue-carry-hands",
)  # fmt: skip
KINDS = ("repeat", "detour", "swap", "wrong")
DETOUR = (2, 4)  # extra steps of a detour
SWAP_SPAN = 3  # a swap exchanges steps at most this far apart


def _steps(plan_steps):
    return tuple(plan_steps)


def repeat(traces, ctx):
    """The second step of the first trace with two, done twice: (trace index, steps, noisy step numbers)."""
    for i, t in enumerate(traces):
        s = t.plan.steps
        if len(s) >= 2:
            return i, (*s[:2], s[1], *s[2:]), (2, 3)
    return None


def _detour_from(task, state, actions):
    """The cheapest cycle of DETOUR steps from `state` back to it in M* (a breadth-first search), or None."""
    parents = {state: None}
    frontier = deque([(state, 0)])
    best = None
    while frontier:
        s, depth = frontier.popleft()
        for a in actions:
            if s & a.pre != a.pre or s & a.pre_neg:
                continue
            nxt = (s & ~a.delete) | a.add
            if nxt == state and depth + 1 >= DETOUR[0]:
                path, x = [a], s
                while parents[x] is not None:
                    x, b = parents[x]
                    path.append(b)
                cycle = list(reversed(path))
                if best is None or sum(b.cost for b in cycle) < sum(b.cost for b in best):
                    best = cycle
            elif nxt not in parents and depth + 1 < DETOUR[1]:
                parents[nxt] = (s, a)
                frontier.append((nxt, depth + 1))
        if best is not None and frontier and frontier[0][1] >= len(best):
            break
    return best


def detour(traces, ctx):
    complete, problems = ctx["complete"], ctx["problems"]
    for i, t in enumerate(traces):
        task = ground(complete, problems[i])
        run = execute(task, [task.action(op, args) for op, args in t.plan.steps])
        for p in range(1, len(t.plan.steps)):
            cycle = _detour_from(task, run.states[p], task.actions)
            if cycle:
                extra = tuple((a.operator, a.args) for a in cycle)
                steps = (*t.plan.steps[:p], *extra, *t.plan.steps[p:])
                return i, steps, tuple(range(p + 1, p + len(extra) + 1))
    return None


def swap(traces, ctx):
    complete, problems = ctx["complete"], ctx["problems"]
    for i, t in enumerate(traces):
        full, m_tilde = ground(complete, problems[i]), t.task
        s = t.plan.steps
        final = execute(m_tilde, [m_tilde.action(*x) for x in s]).final
        for k in range(len(s) - 1):
            for j in range(k + 1, min(k + SWAP_SPAN, len(s) - 1) + 1):
                if s[k] == s[j]:
                    continue
                swapped = (*s[:k], s[j], *s[k + 1 : j], s[k], *s[j + 1 :])
                run = execute(m_tilde, [m_tilde.action(*x) for x in swapped])
                if not run.strictly_valid or run.final != final:
                    continue  # M~ must not tell: the same end, every step applicable
                if not execute(full, [full.action(*x) for x in swapped]).strictly_valid:
                    return i, swapped, (k + 1, j + 1)
    return None


def wrong(traces, ctx):
    complete, problems = ctx["complete"], ctx["problems"]
    planner = BuiltinPlanner()
    for i, t in enumerate(traces):
        names = {o.name for o in problems[i].objects}
        for j, other in enumerate([*problems, *ctx["others"]]):
            if j == i or not all(set(a.args) <= names for a in other.goal):
                continue
            extra = [a for a in other.goal if a not in problems[i].goal]
            if not extra:
                continue
            both = replace(problems[i], goal=(*problems[i].goal, *extra))
            found = planner.solve(Instance(complete, both)).answer()
            if found is not None and len(found.steps) > len(t.plan.steps):
                return i, tuple(found.steps), tuple(range(1, len(found.steps) + 1))
    return None


MAKERS = {"repeat": repeat, "detour": detour, "swap": swap, "wrong": wrong}


def relaxation(kind: str) -> dict:
    if kind == "repeat":
        return {"unjustified": 1}
    if kind == "detour":
        return {"cut_detours": True}
    if kind == "wrong":
        return {"as_reached": 1}
    return {"reorder": 1}


def plan_success(cs, ctx, tests, limit: float) -> tuple[int, int]:
    """Robust plans (caution 0) over the candidates that reach the goal in M*, of the tests planned."""
    if not cs.candidates:
        return 0, len(tests)
    ok = 0
    for _, problem in tests:
        projected = project_problem(problem, frozenset(ctx["removed"]))
        rr = robust_plan(cs, projected, time_limit=limit, caution=0)
        ok += evaluate_plan(ctx["complete"], problem, rr.plan).success_ge
    return ok, len(tests)


def named(findings, why, trace_name: str, noisy: tuple[int, ...]) -> tuple[bool, bool]:
    """(the noisy trace is named, one of its noisy steps too), by the noise findings or the why: lines that
    single traces out (no model explains it even alone; the smallest set that contradicts itself): not by the
    lines that list every failing trace, M~'s failing steps or the traces a relaxation could reorder."""
    for f in findings:
        if f.trace == trace_name and set(f.steps) & set(noisy):
            return True, True
    singled = [line for line in why if "even alone" in line or line.startswith("the smallest set")]
    trace = any(f.trace == trace_name for f in findings) or any(f"'{trace_name}'" in line for line in singled)
    return trace, False


def run_config(name: str, limit: float, n_tests: int, plan_limit: float, out, kinds=KINDS) -> list[dict]:
    config = configuration(name)
    planner = BuiltinPlanner()
    problems = instances(config, planner)
    removed = frozenset(config.removed)
    incomplete, traces = teacher_traces(config.complete, removed, problems.traces, planner)
    settings = replace(config.settings("ss"), time_limit=limit)
    ctx = {"complete": config.complete, "problems": [p for _, p in problems.traces], "incomplete": incomplete,
           "removed": config.removed, "others": [p for _, p in problems.tests]}  # fmt: skip
    start = time.perf_counter()
    clean = learn(incomplete, traces, settings)
    clean_seconds = time.perf_counter() - start
    clean_keys = {c.model.key for c in clean.candidates}
    tests = problems.tests[:n_tests]
    clean_ok = plan_success(clean, ctx, tests, plan_limit)
    rows = []
    for kind in kinds:
        row = {"config": name, "kind": kind, "clean_candidates": len(clean.candidates),
               "clean_seconds": round(clean_seconds, 3), "clean_complete": clean.complete,
               "clean_plan_success": clean_ok[0], "tests": clean_ok[1]}  # fmt: skip
        made = MAKERS[kind](traces, ctx)
        if made is None:
            row["status"] = "no such noise in these traces"
            rows.append(_emit(row, out))
            continue
        i, steps, noisy_steps = made
        t = traces[i]
        try:
            noisy_trace = make_trace(t.name, incomplete, t.problem, Plan(_steps(steps)))
        except InputError as exc:  # M~ rejects it: `learn` names the trace and step (exit 2)
            row.update(status="rejected as input", trace=t.name, noisy_steps=list(noisy_steps), input_error=str(exc),
                       named_trace=True, named_step=True)  # fmt: skip
            rows.append(_emit(row, out))
            continue
        noisy = [*traces[:i], noisy_trace, *traces[i + 1 :]]
        row.update(trace=t.name, noisy_steps=list(noisy_steps), steps=len(steps), status="made")
        start = time.perf_counter()
        find_noise(noisy, settings)
        diagnosis_seconds = time.perf_counter() - start
        start = time.perf_counter()
        exact = learn(incomplete, noisy, settings)
        why = []
        if exact.complete and not exact.candidates and not exact.stats.unexplained:
            why = why_no_candidate(incomplete, noisy, settings, exact.stats)
        exact_seconds = time.perf_counter() - start
        name_trace, name_step = named(exact.noise, why, t.name, noisy_steps)
        row.update(
            diagnosis_seconds=round(diagnosis_seconds, 4),
            exact_seconds=round(exact_seconds, 3),
            exact_outcome="unexplained" if exact.stats.unexplained else (
                "candidates" if exact.candidates else ("empty" if exact.complete else "stopped")),
            exact_candidates=len(exact.candidates),
            exact_same=({c.model.key for c in exact.candidates} == clean_keys),
            exact_verdict=_verdict({c.model.key for c in exact.candidates}, clean_keys),
            findings=[f.line() for f in exact.noise],
            why=why,
            named_trace=name_trace,
            named_step=name_step,
        )  # fmt: skip
        relax = relaxation(kind)
        start = time.perf_counter()
        relaxed = learn(incomplete, noisy, replace(settings, **relax))
        relaxed_seconds = time.perf_counter() - start
        keys = {c.model.key for c in relaxed.candidates}
        verdict = _verdict(keys, clean_keys)
        # what the other traces alone give: all a learner that sets the trace aside can know
        alone = {c.model.key for c in learn(incomplete, [*traces[:i], *traces[i + 1 :]], settings).candidates}
        ok = clean_ok if verdict == "equal" else plan_success(relaxed, ctx, tests, plan_limit)
        row.update(
            relaxation=relax,
            relaxed_seconds=round(relaxed_seconds, 3),
            relaxed_complete=relaxed.complete,
            relaxed_candidates=len(relaxed.candidates),
            relaxed_verdict=verdict,
            relaxed_vs_without=_verdict(keys, alone) if len(traces) > 1 else None,
            relaxed_needs=sorted({json.dumps(_needs(c)) for c in relaxed.candidates}),
            relaxed_plan_success=ok[0],
        )
        rows.append(_emit(row, out))
    return rows


def _needs(c) -> list:
    """What a relaxed candidate needed: excused steps, traces set aside, traces judged by their end (and the
    reorderings, when it has any)."""
    return [c.excused, c.set_aside, c.as_reached, *([c.reordered] if c.reordered else [])]


def _verdict(keys: set, reference: set) -> str:
    return "equal" if keys == reference else "superset" if keys > reference else "other"


def _emit(row: dict, out) -> dict:
    line = json.dumps(row)
    if out is not None:
        out.write(line + "\n")
        out.flush()
    print(f"{row['config']:<20} {row['kind']:<7} {row['status']:<12} "
          f"named={row.get('named_trace')}/{row.get('named_step')} exact={row.get('exact_outcome')} "
          f"{row.get('exact_seconds')}s relaxed={row.get('relaxed_verdict')} {row.get('relaxed_seconds')}s "
          f"(clean {row['clean_seconds']}s) plans={row.get('relaxed_plan_success')}/{row['clean_plan_success']}",
          flush=True)  # fmt: skip
    return row


def summary(rows: list[dict]) -> list[str]:
    lines = [
        "| kind | cases | named trace | named step | clean set (or superset) | set without the trace |"
        " plans in M* (noisy / clean) | median time: diagnosis, exact run, relaxed run (/ clean run) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for kind in KINDS:
        made = [r for r in rows if r["kind"] == kind and r["status"] == "made"]
        rejected = [r for r in rows if r["kind"] == kind and r["status"] == "rejected as input"]
        n = len(made) + len(rejected)
        if not n:
            continue
        trace = sum(r["named_trace"] for r in made + rejected)
        step = sum(r["named_step"] for r in made + rejected)
        # against a clean run that the limit stopped, the clean set is unknown: such cases are left out
        judged = [r for r in made if r["clean_complete"]]
        found = sum(r["relaxed_verdict"] in ("equal", "superset") for r in judged)
        plans = sum(r["relaxed_plan_success"] for r in judged)
        clean_plans = sum(r["clean_plan_success"] for r in judged)
        tests = sum(r["tests"] for r in judged)

        def ratio(key: str, rs=made) -> str:
            vals = sorted(r[key] / max(r["clean_seconds"], 1e-3) for r in rs)
            return f"{vals[len(vals) // 2]:.2f}x" if vals else "-"

        without = sum(r.get("relaxed_vs_without") in ("equal", "superset") for r in judged)
        rejects = f" ({len(rejected)} rejected as input)" if rejected else ""
        lines.append(
            f"| {kind} | {n}{rejects} | {trace} | {step} | {found} of {len(judged)} |"
            f" {without} of {len(judged)} | {plans} / {clean_plans} of {tests} | {ratio('diagnosis_seconds')},"
            f" {ratio('exact_seconds')}, {ratio('relaxed_seconds')} |"
        )
    return lines


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("configs", nargs="*", default=list(DEFAULT))
    ap.add_argument("--limit", type=float, default=30.0, help="time limit of every learn run (s)")
    ap.add_argument("--tests", type=int, default=2, help="test problems planned per configuration")
    ap.add_argument("--plan-limit", type=float, default=10.0, help="time limit of every robust plan (s)")
    ap.add_argument("--json", type=Path, default=None, help="append every case as a JSON line")
    ap.add_argument("--kinds", default=",".join(KINDS), help="the kinds of noise to make (comma-separated)")
    ap.add_argument("--summary", type=Path, default=None, help="only print the summary of a --json file")
    args = ap.parse_args(argv)
    if args.summary:
        for line in summary([json.loads(x) for x in args.summary.read_text().splitlines()]):
            print(line)
        return 0
    out = args.json.open("a") if args.json else None
    rows = []
    for name in args.configs:
        rows += run_config(name, args.limit, args.tests, args.plan_limit, out, args.kinds.split(","))
    for line in summary(rows):
        print(line)
    return 0


if __name__ == "__main__":
    sys.exit(main())
