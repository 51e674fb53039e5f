"""The teaching curve: candidates against traces, in a configuration's order and as `suggest` picks them.

Both curves start from the configuration's first trace (with no trace at all the only
candidate is M~ itself, so no problem can split anything and there is nothing to
choose). Curve (a) then adds the configuration's own traces in their order. Curve (b)
adds one trace at a time: `suggest` ranks a pool of generated problems (the
benchmark's seeded generator, projected onto M~) against the current candidates, the
teacher M* solves the top one optimally, and SS learns again from all traces so far.
It stops when the candidate set is within the final set of (a) (the same models, or
fewer of them), when `suggest` finds every pool problem useless (a single candidate, or
candidates no pool problem tells apart: it has nothing to ask for), or after as many
traces as the configuration has.

Each curve counts the traces it needs to reach (a)'s final set: for (a) the first k
with that set, for (b) the first k whose set is contained in it.
"""

from __future__ import annotations

import time

from concretize.errors import InputError
from concretize.evaluation.configs import Configuration, instances
from concretize.evaluation.generators import BENCHMARKS, complete_domain, problem_stream
from concretize.planning.outcome import Budget
from concretize.strips.model import Domain, Problem
from concretize.traces.projection import project_domain, project_problem

POOL = 50
MAX_REPEATS = 1000  # draws in a row that bring no new problem before a pool is taken as all there is


def removed_from(benchmark: str, incomplete: Domain) -> frozenset[str]:
    """The predicates of the benchmark's M* that M~ lacks; an error unless M~ is M* without them."""
    complete = complete_domain(benchmark)
    removed = frozenset(p.name for p in complete.predicates) - {p.name for p in incomplete.predicates}
    if project_domain(complete, removed).operators != incomplete.operators:
        raise InputError(
            f"the candidates' incomplete model is not the {benchmark} domain with some predicates removed "
            f"(--generate draws problems of that domain)"
        )
    return removed


def generated_pool(
    benchmark: str,
    incomplete: Domain,
    count: int,
    seed: int | str,
    exclude: set | None = None,
    budget: Budget | None = None,
) -> list[tuple[str, Problem, Problem]]:
    """Up to `count` problems of the benchmark's generator (seeded) as (name, problem in M*, projection onto M~).

    Problems equal to one in `exclude` (keys (objects, init, goal)) or drawn before are skipped.
    A generator with fewer distinct problems than asked for (packing has a few dozen) gives
    them all: the draw stops after MAX_REPEATS draws in a row bring nothing new. The draw also
    stops when the process is past `budget` (time or memory), with the problems drawn so far.
    """
    if benchmark not in BENCHMARKS:
        raise InputError(f"unknown benchmark '{benchmark}' (choose one of: {', '.join(BENCHMARKS)})")
    if count < 1:
        raise InputError(f"--count must be at least 1, got {count}")
    removed = removed_from(benchmark, incomplete)
    taken = set(exclude or ())
    pool = []
    repeats = 0
    for _, problem in problem_stream(benchmark, seed, prefix="p"):
        key = (problem.objects, problem.init, problem.goal)
        if key in taken:
            repeats += 1
            if repeats == MAX_REPEATS:
                break
            continue
        repeats = 0
        taken.add(key)
        pool.append((problem.name, problem, project_problem(problem, removed)))
        if len(pool) == count or (budget is not None and budget.exceeded() is not None):
            break
    if not pool:
        raise InputError(f"the {benchmark} generator drew no problem that is not already a trace or a test problem")
    return pool


def teaching_curve(
    config: Configuration, time_limit: float, pool_size: int = POOL, version: str = "", planner: str = "builtin"
) -> dict:
    """The two curves of one configuration, as a results record (method `teach`).

    `time_limit` bounds the whole curve (every learning run and every ranking of the pool):
    when it runs out the record is a timeout holding the curves as far as they got. `planner`
    makes the teacher's plans and answers C3 in every learning run and ranking.
    """
    from concretize.api import learn
    from concretize.evaluation.configs import true_model_key
    from concretize.learning.modelspace import ModelSpace
    from concretize.planning.backends import make_planner
    from concretize.teaching.suggest import suggest
    from concretize.traces.teacher import teacher_traces

    started = time.time()
    deadline = time.monotonic() + time_limit
    teacher = make_planner(planner)
    problems = instances(config, teacher)
    removed = frozenset(config.removed)
    complete = config.complete
    incomplete, traces = teacher_traces(complete, removed, problems.traces, teacher)
    record: dict = {
        "config": config.name,
        "domain": config.benchmark,
        "removed": list(config.removed),
        "n_removed": len(config.removed),
        "method": "teach",
        "traces": len(traces),
        "pool": pool_size,
        "suite_time_limit": time_limit,
        "planner": planner,
        "version": version,
    }

    def timeout(where: str) -> dict:
        record.update(
            status="timeout",
            reason=f"the time limit of {time_limit:g} s ran out {where}",
            seconds=round(time.time() - started, 3),
        )
        return record

    def learned(ts):
        """The learning result on traces `ts` and its candidate keys; None for the keys when the limit ran out."""
        left = deadline - time.monotonic()
        if left <= 0:
            return None, None
        r = learn(incomplete, ts, config.settings("ss", time_limit=left, planner=planner))
        return r, (frozenset(c.model.key for c in r.candidates) if r.complete else None)

    last = learned(traces)  # first, so that a configuration whose full run times out costs one limit
    final = last[1]
    if final is None:
        return timeout("learning from every trace")
    own_sets = [learned(traces[: k + 1]) for k in range(len(traces) - 1)] + [last]
    own = [keys for _, keys in own_sets]
    record["curve_own"] = [None if k is None else len(k) for k in own]
    record["final_candidates"] = len(final)
    if any(k is None for k in own):
        return timeout("learning the own order's curve")
    record["traces_to_final_own"] = next(k + 1 for k, keys in enumerate(own) if keys == final)

    taken = {(p.objects, p.init, p.goal) for _, p in (*problems.traces, *problems.tests)}
    pool = generated_pool(config.benchmark, incomplete, pool_size, f"{config.seed}/pool", taken)
    record["pool"] = len(pool)  # fewer than asked when the generator has no more distinct problems
    chosen = [traces[0]]
    result, keys = own_sets[0]
    curve: list[int | None] = [len(keys)]
    picks: list[dict] = []
    record.update(curve_suggested=curve, picks=picks)
    suggest_seconds = 0.0

    def reached(keys) -> bool:
        return bool(keys) and keys <= final

    truth = true_model_key(complete, removed, ModelSpace(incomplete, config.max_arity))
    while not reached(keys) and len(chosen) < len(traces) and pool:
        truth_file = next((c.file for c in result.candidates if c.model.key == truth), None)
        if len(result.candidates) == 1:  # every problem is useless for a single candidate: nothing to rank
            record["stopped"] = {"traces": len(chosen), "candidates": 1, "m_star_candidate": bool(truth_file)}
            break
        left = deadline - time.monotonic()
        if left <= 0:
            return timeout(f"before ranking the pool for trace {len(chosen) + 1}")
        t = time.perf_counter()
        ranking = suggest(
            result, [(name, projected) for name, _, projected in pool], time_limit=left, planner=planner
        )
        suggest_seconds += time.perf_counter() - t
        record["suggest_seconds"] = round(suggest_seconds, 3)
        if not ranking.complete:
            unscored = f"{len(ranking.unscored)} of {len(pool)} problems unscored"
            return timeout(f"ranking the pool for trace {len(chosen) + 1} ({unscored})")
        top = ranking.ranked[0]
        if top.verdict == "useless":
            record["stopped"] = {"traces": len(chosen), "candidates": curve[-1], "m_star_candidate": bool(truth_file)}
            break
        # What the score predicts for M* as the teacher, when M* is a candidate (without unknown start facts).
        predicted = None
        if config.init_facts == 0:
            predicted = next((t for t in top.teachers if t.model == truth_file), None)
        name, problem, _ = next(entry for entry in pool if entry[0] == top.name)
        pool = [entry for entry in pool if entry[0] != name]
        _, (trace,) = teacher_traces(complete, removed, [(f"suggested{len(chosen) + 1}-{name}", problem)], teacher)
        chosen.append(trace)
        result, keys = learned(chosen)
        if keys is None:
            return timeout(f"learning with suggested trace {len(chosen)}")
        picks.append(
            {
                "problem": name,
                "score": float(top.score),
                "verdict": top.verdict,
                "predicted_survivors": float(top.expected_survivors),
                "predicted_for_m_star": None if predicted is None else [len(predicted.best), len(predicted.worst)],
                "m_star_candidate": truth_file is not None,
                "pool_splitting": sum(1 for r in ranking.ranked if r.verdict != "useless"),
                "pool": len(ranking.ranked),
                "candidates_before": curve[-1],
                "candidates_after": len(keys),
            }
        )
        curve.append(len(keys))
    record["traces_to_final_suggested"] = len(curve) if reached(keys) else None
    record["suggest_seconds"] = round(suggest_seconds, 3)
    record["status"] = "ok"
    record["seconds"] = round(time.time() - started, 3)
    return record
