"""The Python API and the one pipeline behind it, which the command line and the benchmarks use too.

learn:        read the traces -> search the model space -> weigh the candidates -> write them
robust_plan:  read the candidates -> build the worlds -> search the robust plan (and the default) -> write it
suggest:      read the candidates -> score each teaching problem by the candidates a demonstration would leave
evaluate:     read M*, a problem and a plan -> execute it (GE, strict) -> the optimal cost beside it
compile_pff:  read the candidates -> build the worlds -> compile them into one PFF problem -> write it
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING

from concretize.errors import InputError, SettingError
from concretize.learning.candidates import CandidateSet, read_candidates, write_candidates
from concretize.learning.completion import complete_candidates
from concretize.learning.noise import detour_cuts, find_noise, unexplained
from concretize.learning.search import Progress, search_models
from concretize.learning.settings import LearnSettings
from concretize.learning.stats import LearnStats
from concretize.outputs import OutputDir, OutputFile, prepare_dir, prepare_file
from concretize.planning.outcome import check_time_limit
from concretize.strips.model import Domain, Problem, allows_negative
from concretize.strips.pddl_io import parse_domain, parse_problem
from concretize.traces.teacher import Trace, load_trace_dir

if TYPE_CHECKING:
    from concretize.planning.plan_evaluation import PlanEvaluation
    from concretize.robust.compile_pff import Compiled
    from concretize.robust.planner import RobustResult
    from concretize.robust.settings import RobustSettings
    from concretize.strips.plans import Plan
    from concretize.teaching.suggest import Suggestions


def learn(
    domain: Domain | str | Path | None,
    traces: list[Trace] | str | Path,
    settings: LearnSettings | None = None,
    *,
    out: str | Path | OutputDir | None = None,
    force: bool = False,
    progress: Progress | None = None,
    **options,
) -> CandidateSet:
    """Search the candidate models of an incomplete domain that explain the traces.

    `domain` is M~ (a `Domain` or a PDDL path; None takes the trace directory's
    domain.pddl); `traces` is a trace directory or a list of `Trace`. The search is
    `settings`, or the `LearnSettings` made of `options` (`method="os"`, `init_facts=1`,
    ...; `slack`, `unjustified`, `drop_traces`, `cut_detours`, `as_reached` relax the model test for imperfect
    teachers).
    Before searching, the traces are checked for what no model explains (learning/noise.py,
    the result's `noise`); if more traces than `drop_traces` have such a finding, nothing is
    searched (no candidates; `stats.unexplained` names them). With `out`, the weighted
    candidate set is written there as by `concretize learn`:
    the directory is checked before the search (it must not hold anything but an earlier
    result of concretize, and that only with `force`) and written whole at the end.
    """
    if settings is None:
        settings = LearnSettings(**options)
    elif options:
        raise TypeError("learn() takes either settings or keyword options, not both")
    settings.check()
    started = time.perf_counter()
    inputs = [p for p in (domain, traces) if isinstance(p, str | Path)]
    target = None if out is None else prepare_dir(out, "learn", inputs, force)
    try:
        domain, traces = read_traces(domain, traces)
        if settings.negative_edits and not allows_negative(domain.requirements):
            raise SettingError("negative_edits", "needs M~ to declare :negative-preconditions in its :requirements")
        noise = find_noise(traces, settings)
        exact = replace(settings, unjustified=0, cut_detours=False, as_reached=0)
        must = frozenset(f.trace for f in find_noise(traces, exact) if f.proven)
        stop = unexplained(noise, settings)
        reached = sorted(must - {f.trace for f in noise if f.proven})
        if settings.as_reached and len(reached) > settings.as_reached:
            stop = reached  # more traces go on after their goal than --as-reached may judge by what they reached
        if stop:  # no model within the bounds explains these traces: nothing to search
            candidates, stats = [], LearnStats(settings.method, settings.planner, len(traces), unexplained=stop)
        else:  # each trace with a proven finding, when excused steps lift it, excuses at least one step
            for f in noise if progress is not None else ():  # named now, not only when the search ends
                progress({"note": f"noise (before the search): {f.line(searching=True)}"})
            candidates, stats = search_models(domain, traces, settings, progress, must, detour_cuts(noise))
        deadline = None if settings.time_limit is None else started + settings.time_limit
        complete_candidates(domain, candidates, traces, stats, deadline, settings.planner)
        demonstrated = sorted({op for t in traces for op, _ in t.plan.steps})
        result = CandidateSet(domain, candidates, stats, settings, [t.name for t in traces], demonstrated, noise)
        if target is not None:
            write_candidates(target, result)
    finally:
        if target is not None:
            target.release()
    return result


def read_traces(domain: Domain | str | Path | None, traces: list[Trace] | str | Path) -> tuple[Domain, list[Trace]]:
    """M~ and the traces, each read from its path unless given as objects."""
    if domain is not None and not isinstance(domain, Domain):
        domain = parse_domain(domain)
    if not isinstance(traces, list):
        domain, traces = load_trace_dir(traces, domain)
    if domain is None:
        raise TypeError("learn() needs a domain when traces are given as a list")
    return domain, traces


def robust_plan(
    candidates: CandidateSet | str | Path,
    problem: Problem | str | Path,
    settings: RobustSettings | None = None,
    *,
    out: str | Path | OutputFile | None = None,
    report: str | Path | OutputFile | None = None,
    progress: Callable[[dict], None] | None = None,
    **options,
) -> RobustResult:
    """The plan most likely to reach the goal over the candidate worlds, cheapest among those.

    `candidates` is a `CandidateSet` or a candidate directory written by `learn`;
    `problem` the projected problem (a `Problem` or a PDDL path, read against M~).
    The worlds and the search are `settings`, or the `RobustSettings` made of `options`
    (`caution=0`, `time_limit=10`, `memory_limit=2048` (MiB), `init_completions="powerset"`, ...).
    The result carries the probability re-checked in every world, the proven upper bound (equal
    to it unless `time_limit`, `memory_limit` or `max_expansions` stopped the search), the bets
    it makes (robust/bets.py) and the default plan (optimal in M~, found by `planner`; none if
    None) for comparison. With
    `out`, the plan is written there in IPC format and the JSON report beside it as
    `out.json` (or to `report`); both are checked before the search and written whole.
    `caution` (default 0.5) is the share of each candidate's weight given to its safe
    completion (robust/worlds.py); 0 plans over the minimal candidates alone, as the paper.
    When a budget stops the search before it beats the default plan (or, with caution, the
    robust plan over the paper's worlds, searched in what is left of the time limit: the first
    search takes two thirds of it), that plan is the result (`fallback` names it). `progress` is
    called with `{"line": ...}` during the search.
    """
    from concretize.planning.backends import make_planner
    from concretize.planning.outcome import Budget
    from concretize.robust.bets import find_bets
    from concretize.robust.planner import default_plan, fall_back, plan_over_worlds, report_file, valued
    from concretize.robust.settings import RobustSettings
    from concretize.robust.worlds import build_worlds

    if settings is None:
        settings = RobustSettings.given(**options)
    elif options:
        raise TypeError("robust_plan() takes either settings or keyword options, not both")
    settings.check()
    s, time_limit = settings, settings.time_limit
    inputs = [p for p in (candidates, problem) if isinstance(p, str | Path)]
    targets = []
    try:
        if out is not None:
            targets = [prepare_file(out, inputs)]
            targets.append(prepare_file(report or report_file(targets[0].shown), inputs))
        cs = candidates if isinstance(candidates, CandidateSet) else read_candidates(candidates)
        if not isinstance(problem, Problem):
            problem = read_projected_problem(problem, cs)
        # The time limit covers drawing the worlds too: a huge --samples stops drawing at it.
        deadline = None if time_limit is None else time.perf_counter() + time_limit
        worlds = build_worlds(cs, problem, s.init_completions, s.max_worlds, s.samples, s.seed, s.caution, deadline)
        if deadline is not None:
            time_limit = max(0.01, deadline - time.perf_counter())  # what the worlds left
        # With safe completions a search over the paper's worlds may follow: it keeps a third of the time.
        first = time_limit if time_limit is None or not worlds.safe_models else time_limit * 2 / 3
        try:
            result = plan_over_worlds(worlds, first, s.max_expansions, progress=progress,
                                      memory_limit=s.memory_limit)  # fmt: skip
        except InputError as exc:  # e.g. no world can solve the problem: name its file
            raise (exc.located(problem.file) if problem.file else exc) from None
        if s.planner is not None and not result.interrupted:
            # What is left of the time limit, at least half a second (the fallback needs the default plan).
            left = None if deadline is None else max(0.5, deadline - time.perf_counter())
            if progress is not None:
                progress({"line": "default plan: the optimal plan in M~"})
            result.default = default_plan(worlds, make_planner(s.planner), Budget.within(left, s.memory_limit))
            fall_back(result, result.default, "default")
        if not result.complete and not result.interrupted and worlds.safe_models:
            # The paper's worlds are fewer: their plan, valued over these worlds, may beat what was found.
            paper_worlds = build_worlds(cs, problem, s.init_completions, s.max_worlds, s.samples, s.seed,
                                        deadline=deadline)  # fmt: skip
            left = None if deadline is None else max(0.01, deadline - time.perf_counter())
            told = _labelled(progress, "paper worlds: ")
            paper = plan_over_worlds(paper_worlds, left, s.max_expansions, progress=told, memory_limit=s.memory_limit)
            fall_back(result, valued(worlds, paper.plan, paper.cost), "paper")
        result.bets = find_bets(cs, worlds, result.plan)
        if targets:
            result.write(*targets)
    finally:
        for t in targets:
            t.release()
    return result


def _labelled(progress: Progress | None, label: str) -> Progress | None:
    """`progress` with `label` before each line a search passes (the fallback's search, told apart)."""
    if progress is None:
        return None
    return lambda info: progress({**info, "line": label + info["line"]} if "line" in info else info)


def suggest(
    candidates: CandidateSet | str | Path,
    problems: list[Problem | str | Path],
    *,
    max_worlds: int | None = None,
    time_limit: float | None = None,
    planner: str = "builtin",
    memory_limit: int | None = None,
) -> Suggestions:
    """Rank teaching problems by how much a demonstration on each is expected to shrink the candidates.

    `problems` are projected problems (`Problem`s or PDDL paths, read against M~; for a
    pool from a benchmark's seeded generator, `evaluation.teaching.generated_pool`). The
    result's `ranked` list is best first: lowest expected surviving weight, ties between a
    teacher's optimal plans broken against us (teaching/suggest.py). Up to `max_worlds` (512)
    teacher worlds per problem are enumerated, beyond that they are sampled. With
    `time_limit` (seconds) or `memory_limit` (MiB) the problems left unscored when it runs out are
    named in `unscored` and the ranking covers the others (`complete` is False). `planner` (builtin, fd, symk,
    auto) answers the model test's optimality searches; the ranking does not depend on it.
    """
    from concretize.robust.worlds import require_candidates
    from concretize.teaching.suggest import DEFAULT_MAX_WORLDS
    from concretize.teaching.suggest import suggest as _suggest

    cs = candidates if isinstance(candidates, CandidateSet) else read_candidates(candidates)
    require_candidates(cs)
    if not problems:
        raise InputError("no problems to rank")
    pool = [(p.name, p) if isinstance(p, Problem) else (str(p), read_projected_problem(p, cs)) for p in problems]
    names = [n for n, _ in pool]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise InputError(f"problem '{twice[0]}' is given twice")
    check_time_limit(time_limit)
    return _suggest(
        cs,
        pool,
        max_worlds=DEFAULT_MAX_WORLDS if max_worlds is None else max_worlds,
        time_limit=time_limit,
        planner=planner,
        memory_limit=memory_limit,
    )


def evaluate(
    domain: Domain | str | Path,
    problem: Problem | str | Path,
    plan: str | Path,
    *,
    planner: str | None = "builtin",
    time_limit: float | None = None,
    memory_limit: int | None = None,
) -> tuple[Plan, PlanEvaluation]:
    """A plan (an IPC plan file, read and checked) and how it fares in a model, usually the complete M*: generous
    and strict execution from the problem's initial state, and beside it the optimal cost found by `planner` (None:
    not searched); past `time_limit` (seconds) or `memory_limit` (MiB) that search stops and the optimum is unknown
    (`optimum_stopped` says why)."""
    from concretize.planning.backends import make_planner
    from concretize.planning.outcome import Budget
    from concretize.planning.plan_evaluation import evaluate_plan
    from concretize.strips.plans import read_plan

    check_time_limit(time_limit)
    if not isinstance(domain, Domain):
        domain = parse_domain(domain)
    if not isinstance(problem, Problem):
        problem = parse_problem(problem, domain)
    steps = read_plan(plan, domain, problem)
    budget = Budget.within(time_limit, memory_limit)
    return steps, evaluate_plan(domain, problem, steps, None if planner is None else make_planner(planner), budget)


@dataclass(frozen=True)
class CompiledProblem:
    """What `compile_pff` wrote (`domain_file`, `problem_file`), and with a plan its probability both ways."""

    compiled: Compiled
    domain_file: Path
    problem_file: Path
    warnings: list[str]
    plan_steps: int | None = None  # the plan's steps, without the initialising action
    p_compiled: float | None = None  # its goal probability in the written problem
    p_worlds: float | None = None  # ... and over the worlds (Theorem 5: the same)


def compile_pff(
    candidates: CandidateSet | str | Path,
    problem: Problem | str | Path,
    out: str | Path | OutputDir,
    threshold: float,
    settings: RobustSettings | None = None,
    *,
    plan: str | Path | None = None,
    time_limit: float | None = None,
    force: bool = False,
    header: str = "",
    **options,
) -> CompiledProblem:
    """The paper's compilation (III.H, docs/spec.md §7) of the candidate worlds into one conformant probabilistic
    problem in Probabilistic-FF's language, written to `out` (domain.pddl, problem.pddl; `header` a comment on top).

    The worlds are the candidates alone (no safe completions, docs/search.md) made as `settings` (or the
    `RobustSettings` of `options`: `init_completions`, `max_worlds`, `samples`, `seed`, `memory_limit`) say. With
    `plan` (an IPC plan file, without the initialising action) its goal probability is computed on the written
    problem and over the worlds. The output directory is checked before any work; past `time_limit` (seconds) or
    the memory limit nothing is written and `BudgetStop` is raised.
    """
    from dataclasses import replace as replaced

    from concretize.planning.outcome import Budget
    from concretize.robust.compile_pff import compile_worlds, limit_warnings, write_compiled
    from concretize.robust.pff_evaluation import success_probability
    from concretize.robust.pff_reader import read_compiled
    from concretize.robust.planner import evaluate_steps
    from concretize.robust.settings import RobustSettings
    from concretize.robust.worlds import build_worlds
    from concretize.strips.plans import read_plan

    if settings is None:
        settings = RobustSettings.given(**options)
    elif options:
        raise TypeError("compile_pff() takes either settings or keyword options, not both")
    s = replaced(settings, time_limit=None)  # the robust search's limit: compile has its own
    s.check()
    check_time_limit(time_limit)
    inputs = [p for p in (candidates, problem, plan) if isinstance(p, str | Path)]
    target = prepare_dir(out, "compile", inputs, force)
    try:
        budget = Budget.within(time_limit, s.memory_limit)
        cs = candidates if isinstance(candidates, CandidateSet) else read_candidates(candidates)
        if not isinstance(problem, Problem):
            problem = read_projected_problem(problem, cs)
        ws = build_worlds(cs, problem, s.init_completions, s.max_worlds, s.samples, s.seed, deadline=budget.deadline)
        budget.check()  # a sample cut short by the deadline is not the worlds asked for
        steps = read_plan(plan, cs.incomplete, ws.task.problem) if plan is not None else None  # before any write
        compiled = compile_worlds(ws, threshold, budget)
        domain_file, problem_file = write_compiled(target, compiled, header)
        result = CompiledProblem(compiled, domain_file, problem_file, limit_warnings(compiled))
        if steps is not None:
            p_compiled = success_probability(read_compiled(target.shown), list(steps.steps))
            p_worlds, _ = evaluate_steps(ws, list(steps.steps))
            result = replaced(result, plan_steps=len(steps), p_compiled=p_compiled, p_worlds=float(p_worlds))
    finally:
        target.release()
    return result


def read_projected_problem(path: str | Path, cs: CandidateSet) -> Problem:
    """Read a problem against the candidate set's incomplete model M~, with a hint if it is not projected."""
    from concretize.robust.worlds import require_candidates

    require_candidates(cs)
    try:
        return parse_problem(path, cs.incomplete)
    except InputError as exc:
        if "undeclared predicate" in exc.message:
            exc.message += " (plan takes the problem projected onto the incomplete model M~)"
        raise
