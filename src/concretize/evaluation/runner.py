"""Run (configuration, method) pairs on an executor; one JSON line per finished pair.

A run of a pair: generate the configuration's problems (deterministic in its seed),
teacher traces with the optimal planner in M*, projection, learning with the method
under the time limit, then for SS and OS a robust plan for every held-out problem
from the learned candidates, and the default plan (optimal in M~) for comparison,
both judged in M*. A learning run stopped by the time limit is a timeout (a dash in
Table 1) and gets no plans.

The pairs run on an executor (`concretize.evaluation.executors`: local worker
processes or Ray tasks); the runner alone writes the results file
(`concretize.evaluation.results`). It is append-only: each record is written and
flushed (fsync) as soon as its pair finishes, so a killed run (kill -9 included) loses
only the pairs in flight, and a restarted run skips every pair the file already holds a
complete record of. A pair that raised, or whose worker or task was lost, gets an error
record and runs again on the next run. The file is checked and locked before the first
pair runs.
"""

from __future__ import annotations

import platform
import subprocess
import time
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, wait
from pathlib import Path

from concretize.evaluation import TEACH
from concretize.evaluation.configs import Configuration
from concretize.evaluation.executors import Executor, LocalExecutor
from concretize.evaluation.results import append_record, open_results
from concretize.evaluation.suites import Suite, pair_settings
from concretize.version import __version__

Key = tuple[str, str]  # (configuration, method)


def software_version() -> str:
    """The package version, with the git commit when run from a checkout."""
    try:
        commit = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"],
            cwd=Path(__file__).resolve().parent,
            capture_output=True,
            text=True,
            timeout=5,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        commit = ""
    return f"{__version__}+{commit}" if commit else __version__


def run_pair(config: Configuration | str, method: str, suite: Suite, version: str | None = None) -> dict:
    """Everything Table 1 and Fig. 2 need about one configuration (or its name) and one method.

    `version` names the software that ran (default: asked of git now); the suite runner
    reads it once at its start, before any worker could see a later checkout.
    """
    from concretize.api import learn
    from concretize.evaluation.configs import configuration, instances, true_model_key
    from concretize.learning.compare import compare_models
    from concretize.learning.modelspace import ModelSpace
    from concretize.planning.backends import make_planner
    from concretize.traces.teacher import teacher_traces

    started = time.time()
    if isinstance(config, str):
        config = configuration(config)
    if method == TEACH:
        from concretize.evaluation.teaching import teaching_curve

        version = version or software_version()
        record = teaching_curve(config, suite.time_limit, version=version, planner=suite.planner)
        record["suite"] = suite.name
        record["conditions"] = suite.conditions()
        record["python"] = platform.python_version()
        return record
    planner = make_planner(suite.planner)
    problems = instances(config, planner)
    removed = frozenset(config.removed)
    complete = config.complete
    incomplete, traces = teacher_traces(complete, removed, problems.traces, planner)
    settings = pair_settings(config, method, suite)
    result = learn(incomplete, traces, settings)
    s = result.stats
    space = ModelSpace(incomplete, config.max_arity)
    truth = true_model_key(complete, removed, space)
    record: dict = {
        "config": config.name,
        "domain": config.benchmark,
        "removed": list(config.removed),
        "n_removed": len(config.removed),
        "method": method,
        "traces": len(traces),
        "trace_costs": [t.cost for t in traces],
        "status": "ok" if result.complete else "timeout",
        "stop_reason": s.stop_reason,
        "models_searched": s.models_searched,
        "models_generated": s.models_generated,
        "c3_calls": s.c3_calls,
        "candidates": len(result.candidates),
        "true_model_found": any(c.model.key == truth for c in result.candidates),
        "sub_model_found": any(
            compare_models(complete, incomplete, c.domain).verdict in ("equal", "sub-model") for c in result.candidates
        ),
        "learn_seconds": round(s.seconds, 4),
        "peak_memory_mib": round(s.peak_memory_mib, 1),
        "phases": s.phase_seconds(),
        "fail_earlier_trace": s.fail_earlier_trace,
        "os_restarts": s.os_restarts if s.method == "os" else None,
        "model_space": s.model_space,
        "settings": result.settings.to_json(),
        "suite": suite.name,
        "conditions": suite.conditions(),
        "version": version or software_version(),
        "python": platform.python_version(),
        "host": platform.node(),
    }
    if s.method == "os":
        record["candidates_by_traces"] = [it.candidates for it in s.iterations]
    elif method == "ss" and suite.fig2 and result.complete:
        record["candidates_by_traces"] = _prefix_counts(incomplete, traces, config, suite, len(result.candidates))
    tests = problems.tests[: suite.max_tests]
    if result.complete and method != "bf" and result.candidates:
        record.update(_plans(config, tests, result, suite, planner))
    elif result.complete:  # BF: the default plans only
        record.update(_plans(config, tests, None, suite, planner))
        if method != "bf":  # no candidate model (OS can dead-end): nothing to plan on, no test solved
            record.update(
                plan_success=0, avg_cost_increase=None, partial_plans=0, safe_success=0, safe_avg_cost_increase=None,
                safe_partial_plans=0,
            )
    record["seconds"] = round(time.time() - started, 3)
    return record


def _prefix_counts(incomplete, traces, config, suite: Suite, full: int) -> list[int | None]:
    """Fig. 2: the number of SS candidates with the first k traces, k = 1..n."""
    from concretize.api import learn

    limits = {"time_limit": suite.time_limit, "memory_limit": suite.memory_limit, "planner": suite.planner}
    settings = config.settings("ss", **limits)
    counts: list[int | None] = []
    for k in range(1, len(traces)):
        r = learn(incomplete, traces[:k], settings)
        counts.append(len(r.candidates) if r.complete else None)
    return [*counts, full]


def _plans(config, tests, candidates, suite: Suite, planner) -> dict:
    """Robust plans (when candidates are given) and default plans for the held-out problems, judged in M*."""
    from concretize.api import robust_plan
    from concretize.planning.backends import Instance
    from concretize.planning.plan_evaluation import evaluate_plan
    from concretize.traces.projection import project_problem

    removed = frozenset(config.removed)
    complete, incomplete = config.complete, config.incomplete
    robust_ok = default_ok = safe_ok = 0
    increases: list[int] = []
    safe_increases: list[int] = []
    partial = safe_partial = 0
    per_test = []
    for name, problem in tests:
        projected = project_problem(problem, removed)

        def judged(result, problem=problem):
            return result, evaluate_plan(complete, problem, result.plan, planner)

        default = planner.solve(Instance(incomplete, projected)).answer()
        default_eval = evaluate_plan(complete, problem, default.plan, planner) if default else None
        default_ok += bool(default_eval and default_eval.success_ge)
        entry = {"test": name, "default_success": bool(default_eval and default_eval.success_ge)}
        if candidates is not None:
            # The paper's robust plan: over the minimal candidates alone (caution 0).
            rr, ev = judged(robust_plan(candidates, projected, time_limit=suite.plan_time_limit, caution=0))
            robust_ok += ev.success_ge
            partial += rr.partial
            increases.append(rr.cost - ev.optimal_cost)
            entry.update(
                robust_success=ev.success_ge,
                robust_strict=ev.success_strict,
                robust_cost=rr.cost,
                optimal_cost=ev.optimal_cost,
                probability=rr.probability,
                plan_complete=rr.complete,
                unnamed_certain_failure=_unnamed_certain_failure(rr, ev),
            )
            # The safe robust plan: the candidates and their safe completions (the default caution).
            sr, sev = judged(robust_plan(candidates, projected, time_limit=suite.plan_time_limit))
            safe_ok += sev.success_ge
            safe_partial += sr.partial
            safe_increases.append(sr.cost - sev.optimal_cost)
            entry.update(
                safe_success=sev.success_ge,
                safe_cost=sr.cost,
                safe_probability=sr.probability,
                safe_plan_complete=sr.complete,
                safe_bets=len(sr.bets),
                safe_unnamed_certain_failure=_unnamed_certain_failure(sr, sev),
            )
        per_test.append(entry)
    out = {
        "tests": len(tests),
        "default_success": default_ok,
        "per_test": per_test,
    }
    if candidates is not None:
        out.update(
            plan_success=robust_ok,
            avg_cost_increase=round(sum(increases) / len(increases), 3) if increases else None,
            partial_plans=partial,
            safe_success=safe_ok,
            safe_avg_cost_increase=round(sum(safe_increases) / len(safe_increases), 3) if safe_increases else None,
            safe_partial_plans=safe_partial,
            certain_failures=sum(e["robust_success"] is False and e["probability"] == 1.0 for e in per_test),
            unnamed_certain_failures=sum(e["unnamed_certain_failure"] for e in per_test),
            safe_certain_failures=sum(e["safe_success"] is False and e["safe_probability"] == 1.0 for e in per_test),
            safe_unnamed_certain_failures=sum(e["safe_unnamed_certain_failure"] for e in per_test),
        )
    return out


def _unnamed_certain_failure(result, judged) -> bool:
    """A plan that fails in M* although reported at probability 1 without naming a bet."""
    return not judged.success_ge and result.probability == 1.0 and not result.bets


def _task(config_name: str, method: str, suite: Suite, version: str) -> dict:
    """A worker's job: the record, or an error record (never an exception across processes).

    A worker whose concretize is not the runner's (a cluster node installed apart) runs nothing.
    """
    if version.split("+")[0] != __version__:
        why = f"the worker on {platform.node()} has concretize {__version__}, the runner {version}: install the same"
        return lost_record(config_name, method, suite, version, why)
    try:
        return run_pair(config_name, method, suite, version)
    except Exception as exc:  # recorded, so the run goes on and the report shows it
        return lost_record(config_name, method, suite, version, f"{type(exc).__name__}: {exc}")


def unavailable(config_name: str) -> str | None:
    """Why a configuration cannot run here (e.g. `$CONCRETIZE_IPC_DIR` lacks its domain), or None."""
    from concretize.errors import ConcretizeError
    from concretize.evaluation.configs import configuration

    try:
        configuration(config_name).complete  # noqa: B018 - reading the domain is the check
    except ConcretizeError as exc:
        return str(exc)
    return None


def run_suite(
    suite: Suite,
    results: str | Path,
    workers: int | None = None,
    progress: Callable[[dict], None] | None = None,
    warn: Callable[[str], None] | None = None,
    executor: Executor | None = None,
) -> list[dict]:
    """Run every pair of `suite` without a complete record in `results`; returns the records written now.

    The pairs run on `executor` (default: `workers` local worker processes, 1 if None);
    this process alone writes the results file, which is checked and locked before any
    pair runs. `warn` is told of each line of it that is not a complete record (the pair
    of a rejected record runs again).
    """
    if executor is None:
        executor = LocalExecutor(workers)
    out, found = open_results(results)
    try:
        for problem in found.problems:
            if warn:
                warn(problem)
        return _run_pairs(suite, out, found.records, executor, progress)
    finally:
        out.release()


def pairs_to_run(suite: Suite, records: list[dict], missing: dict[str, str] | None = None) -> list[Key]:
    """The pairs of `suite` (`Suite.pairs`: SS and OS first, BF last) without a complete record, not an error,
    made under the suite's conditions (`ran_under`)."""
    done = {(r["config"], r["method"]) for r in records if r["status"] != "error" and ran_under(r, suite)}
    return [(c, m) for c, m in suite.pairs() if (c, m) not in done and c not in (missing or {})]


def ran_under(record: dict, suite: Suite) -> bool:
    """Whether `record` is its pair's result under `suite`: the same conditions (suite, time and memory limits,
    plan time limit, tests, Fig. 2, their version) and the same learning settings.

    A record from before the conditions were recorded (no `conditions`) is judged by what it does hold:
    its `suite`, the time and memory limits of its `settings` (a teaching record's `suite_time_limit`) and
    its number of tests must agree; what it does not hold is taken to agree.
    """
    conditions = record.get("conditions")
    if conditions is not None:
        if conditions != suite.conditions():
            return False
    elif record.get("suite", suite.name) != suite.name:
        return False
    settings = record.get("settings")
    if isinstance(settings, dict) and record["method"] != TEACH:
        if conditions is not None:
            expected = _expected_settings(record["config"], record["method"], suite)
            if expected is not None and settings != expected:
                return False
        elif (settings.get("time_limit"), settings.get("memory_limit")) != (suite.time_limit, suite.memory_limit):
            return False
    if record.get("suite_time_limit", suite.time_limit) != suite.time_limit:
        return False
    tests = record.get("tests")
    return tests is None or suite.max_tests is None or tests <= suite.max_tests


def _expected_settings(config_name: str, method: str, suite: Suite) -> dict | None:
    """The learning settings the suite's pair runs with (None for a configuration this version lacks)."""
    from concretize.errors import ConcretizeError
    from concretize.evaluation.configs import configuration

    try:
        config = configuration(config_name)
    except ConcretizeError:
        return None
    return pair_settings(config, method, suite).to_json()


def lost_record(config_name: str, method: str, suite: Suite, version: str, why: str) -> dict:
    """The error record of a pair that failed or whose worker was lost (it runs again on resume)."""
    return {"config": config_name, "method": method, "status": "error", "error": why, "suite": suite.name,
            "conditions": suite.conditions(), "version": version}  # fmt: skip


def _run_pairs(suite: Suite, out, records: list[dict], executor: Executor, progress) -> list[dict]:
    missing = {c: why for c in suite.configurations if (why := unavailable(c))}
    todo = pairs_to_run(suite, records, missing)
    runnable = [(c, m) for c, m in suite.pairs() if c not in missing]
    done = len(runnable) - len(todo)
    start = time.time()
    version = software_version()
    written: list[dict] = []
    state = {"done": done, "running": 0, "left": len(todo), "total": len(runnable), "skipped": missing,
             "executor": None}  # fmt: skip

    def report(last: dict | None = None) -> None:
        if progress:
            progress({**state, "elapsed": time.time() - start, "last": last})

    if not todo:
        report()
        return written
    with executor:
        state["executor"] = executor.describe()
        report()
        pending: dict = {}
        queue = list(todo)
        while queue or pending:
            while queue and len(pending) < executor.slots():
                c, m = queue.pop(0)
                pending[executor.submit(_task, c, m, suite, version)] = (c, m)
            state.update(running=len(pending), left=len(queue))
            report()
            finished, _ = wait(pending, timeout=1.0, return_when=FIRST_COMPLETED)
            for future in finished:
                c, m = pending.pop(future)
                try:
                    record = future.result()
                except Exception as exc:  # the worker or the task was lost: an error, run again on resume
                    record = lost_record(c, m, suite, version, executor.lost(exc))
                append_record(out, record)
                written.append(record)
                state["done"] += 1
                state.update(running=len(pending), left=len(queue))
                report(record)
    return written
