"""The Python API and the one pipeline behind it, which the command line and the benchmarks use too.

learn:        read the traces -> search the model space -> weigh the candidates -> write them
robust_plan:  read the candidates -> build the worlds -> search the robust plan (and the default) -> write it
suggest:      read the candidates -> score each teaching problem by the candidates a demonstration would leave
evaluate:     read M*, a problem and a plan -> execute it (GE, strict) -> the optimal cost beside it
compile_pff:  read the candidates -> build the worlds -> compile them into one PFF problem -> write it
solve:        read a domain and a problem -> an optimal plan (or one cheaper than a bound) -> write it
check:        read a domain, a problem and a plan -> the plan executed (GE, strict)
remove:       read M* and problems -> project them onto fewer predicates (M~) -> write them
make_traces:  read M*, problems (and plans) -> optimal plans in M*, projected onto M~ -> write the trace directory
compare:      read M* and the candidates -> each candidate compared with M*
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field, replace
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
    from concretize.learning.compare import Comparison
    from concretize.planning.outcome import Outcome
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
    ...; `slack`, `unjustified`, `drop_traces`, `cut_detours`, `as_reached`, `reorder` relax the model test for
    imperfect teachers).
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
        exact = replace(settings, unjustified=0, cut_detours=False, as_reached=0, reorder=0)
        must = frozenset(f.trace for f in find_noise(traces, exact) if f.proven)
        stop = unexplained(noise, settings)
        lifted = sorted(must - {f.trace for f in noise if f.proven})  # tested only as the relaxation changes them
        if settings.as_reached and len(lifted) > settings.as_reached:
            stop = lifted  # more traces go on after their goal than --as-reached may judge by what they reached
        if settings.reorder and len(lifted) > settings.reorder:
            stop = lifted  # more traces no model explains in their order than --reorder may reorder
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
    from concretize.robust.planner import (
        best_candidate_plan,
        default_plan,
        fall_back,
        plan_over_worlds,
        report_file,
        valued,
    )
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
            planner = make_planner(s.planner)
            result.default = default_plan(worlds, planner, Budget.within(left, s.memory_limit))
            fall_back(result, result.default, "default")
            if not result.complete:  # each candidate's own plan, most likely first, in what is left
                if progress is not None:
                    progress({"line": "candidate plans: each candidate's optimal plan, valued over the worlds"})
                domains = [d for c in sorted(cs.candidates, key=lambda c: -c.weight) for d in (c.domain, c.safe) if d]
                fall_back(result, best_candidate_plan(worlds, domains, planner, deadline, s.memory_limit), "candidates")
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


@dataclass(frozen=True)
class Solved:
    """What `solve` found: the planner's `outcome` (`outcome.answer()` the plan and its cost), the plan in IPC
    format (`text`, None without a plan) and the file it was written to (`file`, None without `out`)."""

    outcome: Outcome
    text: str | None = None
    file: Path | None = None


def solve(
    domain: Domain | str | Path,
    problem: Problem | str | Path,
    *,
    planner: str = "builtin",
    bound: int | None = None,
    time_limit: float | None = None,
    memory_limit: int | None = None,
    out: str | Path | OutputFile | None = None,
) -> Solved:
    """An optimal plan of a problem (with `bound`, a plan cheaper than it) found by `planner` (builtin, fd, symk,
    auto). Past `time_limit` (seconds) or `memory_limit` (MiB) the search stops: the outcome's status says which
    (TIME, MEMORY) and there is no plan. No plan cheaper than the bound (or none at all) is an outcome without a
    plan, status NONE. A planner that cannot solve the task raises `PlannerError`. With `out` the plan is
    written there as by `concretize solve` (the file is checked before the search)."""
    from concretize.planning.backends import Instance, make_planner
    from concretize.planning.outcome import Budget, Status
    from concretize.strips.plans import plan_to_text

    check_time_limit(time_limit)
    inputs = [p for p in (domain, problem) if isinstance(p, str | Path)]
    target = None if out is None else prepare_file(out, inputs)
    try:
        if not isinstance(domain, Domain):
            domain = parse_domain(domain)
        if not isinstance(problem, Problem):
            problem = parse_problem(problem, domain)
        budget = Budget.within(time_limit, memory_limit)
        outcome = make_planner(planner).solve(Instance(domain, problem), bound=bound, budget=budget)
        if outcome.status in (Status.TIME, Status.MEMORY):
            return Solved(outcome)
        found = outcome.answer()
        if found is None:
            return Solved(outcome)
        text = plan_to_text(found.plan, found.cost, not (domain.has_action_costs and problem.metric))
        return Solved(outcome, text, None if target is None else target.write(text))
    finally:
        if target is not None:
            target.release()


@dataclass(frozen=True)
class Checked:
    """What `check` read: the domain, the problem and the plan (None where not given), and the plan's
    `evaluation` in the domain (generous and strict execution; None without a plan)."""

    domain: Domain
    problem: Problem | None = None
    plan: Plan | None = None
    evaluation: PlanEvaluation | None = None


def check(
    domain: Domain | str | Path,
    problem: Problem | str | Path | None = None,
    plan: str | Path | None = None,
    *,
    progress: Callable[[Checked], None] | None = None,
) -> Checked:
    """A domain, a problem and a plan read and validated (an error raises `InputError` naming the file), the plan
    executed from the problem's initial state under generous and strict semantics. With action costs every reachable
    action's cost must have a value in the problem. `progress` is called with what is checked so far after the domain
    and after the problem (the command line prints each file's line as soon as it is read)."""
    from concretize.planning.grounding import ground
    from concretize.planning.plan_evaluation import evaluate_plan
    from concretize.strips.plans import read_plan

    if not isinstance(domain, Domain):
        domain = parse_domain(domain)
    checked = Checked(domain)
    if progress is not None:
        progress(checked)
    if problem is None:
        if plan is not None:
            raise InputError("--plan needs --problem")
        return checked
    if not isinstance(problem, Problem):
        problem = parse_problem(problem, domain)
    if domain.has_action_costs and problem.metric:
        ground(domain, problem)  # every reachable action's cost must have a value in the problem
    checked = Checked(domain, problem)
    if progress is not None:
        progress(checked)
    if plan is None:
        return checked
    steps = read_plan(plan, domain, problem)
    return Checked(domain, problem, steps, evaluate_plan(domain, problem, steps))


@dataclass(frozen=True)
class Removed:
    """What `remove` made: M~ (`domain`), the projected problems by file name, the predicates removed and the
    directory written (None without `out`)."""

    domain: Domain
    problems: dict[str, Problem]
    removed: frozenset[str]
    directory: Path | None = None


def remove(
    domain: Domain | str | Path,
    predicates: str | Iterable[str],
    problems: Sequence[str | Path] = (),
    *,
    out: str | Path | OutputDir | None = None,
    force: bool = False,
) -> Removed:
    """M~ from M*: the domain and the problems (PDDL paths) projected onto the predicates but `predicates` (a set
    of names or "p,q"), docs/spec.md §1. A predicate that is not in the domain or occurs in a goal is refused.
    With `out` the directory is written as by `concretize remove` (domain.pddl and each problem under its file
    name), checked before anything is read (`force` replaces an earlier result) and written whole at the end."""
    from concretize.strips.pddl_io import domain_to_pddl, problem_to_pddl
    from concretize.traces.projection import check_removable, project_domain, project_problem

    names = _predicate_names(predicates)
    files = [str(p) for p in problems]
    inputs = [p for p in (domain, *files) if isinstance(p, str | Path)]
    target = None if out is None else prepare_dir(out, "remove", inputs, force)
    try:
        seen: dict[str, str] = {}
        for file in files:
            base = Path(file).name
            if base == "domain.pddl":
                raise InputError(
                    "a problem file may not be called domain.pddl (the name of the projected domain)", file=file
                )
            if base.startswith("."):
                raise InputError("a problem file's name may not start with '.' (hidden files are not read)", file=file)
            if base in seen:
                raise InputError(f"{seen[base]} has the same file name; both would be written to {base}", file=file)
            seen[base] = file
        domain_file = None if isinstance(domain, Domain) else str(domain)
        if not isinstance(domain, Domain):
            domain = parse_domain(domain)
        read = [(file, parse_problem(file, domain)) for file in files]
        check_removable(domain, names, read, domain_file=domain_file)
        # Every input is checked: only now is anything written, all at once.
        incomplete = project_domain(domain, names)
        projected = {Path(file).name: project_problem(problem, names) for file, problem in read}
        written = None
        if target is not None:
            texts = {"domain.pddl": domain_to_pddl(incomplete)}
            texts.update({name: problem_to_pddl(p, incomplete) for name, p in projected.items()})
            written = target.write(texts)
    finally:
        if target is not None:
            target.release()
    return Removed(incomplete, projected, names, written)


def _predicate_names(names: str | Iterable[str]) -> frozenset[str]:
    """Predicate names given as "p,q" (as on the command line) or as names, lower-cased; at least one."""
    from concretize.traces.projection import parse_predicate_list

    return parse_predicate_list(",".join(names) if not isinstance(names, str) else names)


@dataclass(frozen=True)
class MadeTraces:
    """What `make_traces` made: M~ (`incomplete`), the traces, the predicates removed, whether the plans were
    given (`given`) or solved, the directory written (None without `out`, or when a budget stopped it before the
    first trace); and when a budget stopped it, why (`stop_reason`), at which problem (`stopped_at`) and the
    problems left without a trace (`not_made`)."""

    incomplete: Domain
    traces: list[Trace]
    removed: frozenset[str]
    given: bool
    directory: Path | None = None
    stop_reason: str | None = None
    stopped_at: str | None = None
    not_made: list[str] = field(default_factory=list)
    problems: int = 0  # how many problems were asked for


def make_traces(
    domain: Domain | str | Path,
    remove: str | Iterable[str],
    problems: Sequence[str | Path],
    *,
    plans: str | Path | None = None,
    out: str | Path | OutputDir | None = None,
    force: bool = False,
    planner: str = "builtin",
    time_limit: float | None = None,
    memory_limit: int | None = None,
    progress: Callable[[str], None] | None = None,
) -> MadeTraces:
    """Teacher traces: each problem (a PDDL path of M*; the trace is named by its file's stem) solved optimally in
    the complete domain by `planner`, or with `plans` its plan DIR/NAME.plan checked to be executable and optimal
    there, projected onto M~ without `remove` (a set of names or "p,q"). With `out` the trace directory is written
    as by `concretize traces` (checked before anything is read). Past `time_limit` (seconds) or `memory_limit`
    (MiB) the traces made so far are the result (`stop_reason`), written marked partial (nothing when none was
    made). `progress` is called with each problem's name before it is solved or checked."""
    from concretize.planning.backends import make_planner
    from concretize.planning.outcome import Budget
    from concretize.strips.plans import read_plan
    from concretize.traces.projection import check_removable
    from concretize.traces.teacher import TracesStopped, demonstrated_traces, teacher_traces, write_trace_dir

    names = _predicate_names(remove)
    check_time_limit(time_limit)
    files = [str(p) for p in problems]
    plans = None if plans is None else str(plans)
    inputs = [p for p in (domain, *files, plans) if isinstance(p, str | Path)]
    target = None if out is None else prepare_dir(out, "traces", inputs, force)
    try:
        domain_file = None if isinstance(domain, Domain) else str(domain)
        if not isinstance(domain, Domain):
            domain = parse_domain(domain)
        stems = [Path(p).stem for p in files]
        if len(set(stems)) != len(stems):
            raise InputError("two problem files have the same name; trace names must be unique")
        if "domain" in stems:
            file = files[stems.index("domain")]
            raise InputError(
                "a problem file may not be called domain.pddl (the name of the projected domain)", file=file
            )
        for file, stem in zip(files, stems, strict=True):
            if stem.startswith("."):
                raise InputError("a problem file's name may not start with '.' (hidden files are not read)", file=file)
        if plans is not None and not Path(plans).is_dir():
            raise InputError("no such directory (--plans names the directory of the teacher's plans)", file=plans)
        read = [(p, parse_problem(p, domain)) for p in files]
        check_removable(domain, names, read, domain_file=domain_file)
        named = [(Path(p).stem, problem) for p, problem in read]
        solver = make_planner(planner)
        budget = Budget.within(time_limit, memory_limit)
        told = progress if progress is not None else (lambda name: None)
        stopped = None
        try:
            if plans is None:
                incomplete, traces = teacher_traces(domain, names, named, solver, told, budget)
            else:
                demos = []
                for name, problem in named:
                    plan_file = Path(plans) / f"{name}.plan"
                    if not plan_file.exists():
                        raise InputError(f"no teacher's plan for problem '{name}' (--plans {plans})",
                                         file=str(plan_file))  # fmt: skip
                    demos.append((name, problem, read_plan(plan_file, domain, problem)))
                incomplete, traces = demonstrated_traces(domain, names, demos, solver, told, budget)
        except TracesStopped as stop:
            stopped, incomplete, traces = stop, stop.incomplete, stop.traces
        left = [] if stopped is None else [n for n, _ in named[len(traces) :]]
        result = MadeTraces(incomplete, traces, names, plans is not None, problems=len(named))
        if stopped is not None:
            result = replace(result, stop_reason=stopped.reason, stopped_at=stopped.name, not_made=left)
        if target is not None and traces:
            partial = None if stopped is None else {"stop_reason": stopped.reason, "not_made": left}
            written = write_trace_dir(target, incomplete, traces, removed=names, partial=partial)
            result = replace(result, directory=written[0].parent)
    finally:
        if target is not None:
            target.release()
    return result


@dataclass(frozen=True)
class Compared:
    """What `compare` found: M* and the candidate set, one `Comparison` per candidate (in the set's order), the
    predicates of M* that M~ lacks and how many candidates have each verdict."""

    true_domain: Domain
    candidates: CandidateSet
    comparisons: list[Comparison]
    missing: list[str]
    counts: dict[str, int]


def compare(true_domain: Domain | str | Path, candidates: CandidateSet | str | Path) -> Compared:
    """Each candidate against the true model M* it was learned towards (learning/compare.py): which missing
    predicate each invented one is, the edits matched, missing and extra, and a verdict (equal, sub-model,
    super-model, other)."""
    from concretize.learning.compare import VERDICTS, compare_candidates

    true_file = None if isinstance(true_domain, Domain) else str(true_domain)
    if true_file is not None:
        true_domain = parse_domain(true_domain)
    cs = candidates if isinstance(candidates, CandidateSet) else read_candidates(candidates)
    try:
        comparisons = compare_candidates(true_domain, cs)
    except InputError as exc:  # a candidate directory reads only if its models are M~ plus predicates
        raise (exc.located(true_file) if true_file else exc) from None
    counts = {v: sum(1 for c in comparisons if c.verdict == v) for v in VERDICTS}
    missing = sorted(p.name for p in true_domain.predicates if not cs.incomplete.has_predicate(p.name))
    return Compared(true_domain, cs, comparisons, missing, counts)
