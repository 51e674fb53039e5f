"""Teacher traces: projected problems with the teacher's optimal plans (docs/spec.md §2).

A trace directory holds `domain.pddl` (the incomplete model M~) and, per trace
NAME, the projected problem `NAME.pddl` and the teacher's plan `NAME.plan` in
IPC format, optimal in the complete model M* for the unprojected problem.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path

from concretize.errors import InputError
from concretize.outputs import OutputDir, PathLike, prepare_dir, settle_input
from concretize.planning.backends import Instance, Planner
from concretize.planning.execution import Execution, execute, plan_cost, unmet_preconditions
from concretize.planning.grounding import Task, ground
from concretize.planning.outcome import UNLIMITED, Budget, BudgetStop, Outcome, Status
from concretize.strips.model import Domain, Problem
from concretize.strips.pddl_io import domain_to_pddl, parse_domain, parse_problem, problem_to_pddl
from concretize.strips.plans import Plan, format_step, plan_to_text, read_plan
from concretize.traces.dropped import DroppedFacts, dropped_facts, record
from concretize.traces.projection import check_removable, project_domain, project_problem


@dataclass
class Trace:
    """One demonstration: a projected problem, the teacher's plan, its ground task in M~, and the
    start facts projection dropped (known when the trace was made from M*)."""

    name: str
    problem: Problem
    plan: Plan
    task: Task
    cost: int
    dropped: DroppedFacts = field(default_factory=DroppedFacts)

    @property
    def ground_plan(self):
        return [self.task.action(op, args) for op, args in self.plan.steps]


def _natural_key(name: str):
    return [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", name)]


def make_trace(name: str, domain: Domain, problem: Problem, plan: Plan, file: str | None = None) -> Trace:
    """A trace checked against `domain` (M~): the plan must reach the goal under GE."""
    task = ground(domain, problem)
    steps = [task.action(op, args) for op, args in plan.steps]
    run = execute(task, steps)
    if not run.reaches_goal:
        raise _goal_not_reached(name, task, plan, run, file or plan.file)
    return Trace(name, problem, plan, task, plan_cost(steps))


def _false_goals(task: Task, run: Execution) -> str:
    true = set(task.atoms_of(run.final)) | task.static_true
    unmet = [str(a) for a in task.problem.goal if a not in true]
    unmet += [f"(not {a})" for a in task.problem.goal_neg if a in true]
    return " ".join(unmet)


def _first_skipped(task: Task, plan: Plan, run: Execution) -> str:
    i = run.first_skipped
    why = " ".join(unmet_preconditions(task, *plan.steps[i], run.states[i]))
    return f"step {i + 1}, {format_step(plan.steps[i])}, is not applicable (unmet: {why})"


def _goal_not_reached(name: str, task: Task, plan: Plan, run: Execution, file: str | None) -> InputError:
    """Which goal literals fail at the end and, if a step was skipped, which step and why."""
    message = (
        f"trace '{name}': the plan does not reach the goal in the incomplete model under generous execution "
        f"(false after the last step: {_false_goals(task, run)})"
    )
    line = None
    if run.skipped:
        message += f"; {_first_skipped(task, plan, run)}"
        line = plan.line_of(run.first_skipped)
    message += "; a teacher's plan, optimal in M*, always reaches the goal in M~ (docs/spec.md §2)"
    return InputError(message, file=file, line=line)


def load_trace_dir(directory: str | Path, domain: Domain | None = None) -> tuple[Domain, list[Trace]]:
    """Read and check a trace directory; `domain` overrides its `domain.pddl`."""
    d = Path(directory)
    if not d.exists():
        raise InputError("no such trace directory", file=str(d))
    if not d.is_dir():
        raise InputError("not a directory; expected a trace directory (domain.pddl, NAME.pddl, NAME.plan)", file=str(d))
    settle_input(d)  # not half of a result whose write was stopped (before its files are listed)
    try:
        entries = [p for p in d.iterdir() if not p.name.startswith(".")]
    except OSError as exc:
        raise InputError(f"cannot read the trace directory: {exc.strerror}", file=str(d)) from None
    if not entries:
        raise InputError("the trace directory is empty (expected domain.pddl, NAME.pddl, NAME.plan)", file=str(d))
    if domain is None:
        if (d / "domain.pddl").exists() and not (d / "domain.pddl").is_file():
            raise InputError("is not a regular file: a trace directory holds only files", file=str(d / "domain.pddl"))
        if not (d / "domain.pddl").exists():
            raise InputError("the trace directory has no domain.pddl (the incomplete model)", file=str(d))
        domain = parse_domain(d / "domain.pddl")
    problems = {p.stem: p for p in d.glob("*.pddl") if p.name != "domain.pddl"}
    plans = {p.stem: p for p in d.glob("*.plan")}
    for p in sorted([*problems.values(), *plans.values()]):
        if not p.is_file():
            raise InputError("is not a regular file (a pipe, a device or a directory): a trace directory holds "
                             "only files", file=str(p))  # fmt: skip
    if not problems and not plans:
        raise InputError("the trace directory holds no traces (NAME.pddl with NAME.plan)", file=str(d))
    for name in sorted(set(plans) - set(problems)):
        raise InputError(f"plan without a problem: expected {name}.pddl beside it", file=str(plans[name]))
    for name in sorted(set(problems) - set(plans)):
        raise InputError(f"problem without a plan: expected {name}.plan beside it", file=str(problems[name]))
    traces = []
    for name in sorted(problems, key=_natural_key):
        problem = parse_problem(problems[name], domain)
        plan = read_plan(plans[name], domain, problem)
        traces.append(make_trace(name, domain, problem, plan, file=str(plans[name])))
    return domain, traces


def write_trace_dir(
    directory: PathLike | OutputDir,
    domain: Domain,
    traces: list[Trace],
    force: bool = False,
    removed: frozenset[str] | None = None,
    partial: dict | None = None,
) -> list[Path]:
    """Write the trace directory whole: `domain.pddl` and NAME.pddl / NAME.plan per trace; returns their paths.

    Its `.concretize.json` records, per trace, the start facts projection dropped (dropped.py),
    when given the `removed` predicates, and `partial` (why a budget stopped it, the problems not made)."""
    out = prepare_dir(directory, "traces", force=force)
    files = {"domain.pddl": domain_to_pddl(domain)}
    unit = not (domain.has_action_costs and any(t.problem.metric for t in traces))
    for t in traces:
        files[f"{t.name}.pddl"] = problem_to_pddl(t.problem, domain)
        files[f"{t.name}.plan"] = plan_to_text(t.plan, t.cost, unit)
    marker = record({t.name: t.dropped for t in traces}, removed)
    if partial is not None:
        marker["partial"] = partial
    d = out.write(files, marker)
    return [d / name for name in files]


class TracesStopped(BudgetStop):
    """A budget stopped making the traces at problem `name`: `traces` are the ones made before it."""

    def __init__(self, reason: str, name: str, incomplete: Domain, traces: list[Trace]) -> None:
        super().__init__(reason)
        self.name = name
        self.incomplete = incomplete
        self.traces = traces


def _answer(outcome: Outcome, budget: Budget, name: str, incomplete: Domain, traces: list[Trace]):
    """The planner's answer; TracesStopped when the budget stopped it (no answer, nothing proven)."""
    if outcome.status in (Status.TIME, Status.MEMORY):
        reason = budget.stop_reason() or outcome.detail or outcome.status.value
        raise TracesStopped(reason, name, incomplete, traces)
    return outcome.answer()


def teacher_traces(
    complete: Domain,
    removed: frozenset[str],
    problems: list[tuple[str, Problem]],
    planner: Planner,
    working_on: Callable[[str], None] | None = None,
    budget: Budget = UNLIMITED,
) -> tuple[Domain, list[Trace]]:
    """Optimal plans in M* for `problems` (name, problem), projected onto M~; `working_on` is told
    the name of each problem before it is solved (a progress line). Past `budget`: TracesStopped."""
    check_removable(complete, removed, [(n, p) for n, p in problems])
    incomplete = project_domain(complete, removed)
    traces: list[Trace] = []
    for name, problem in problems:
        if working_on is not None:
            working_on(name)
        if (reason := budget.stop_reason()) is not None:
            raise TracesStopped(reason, name, incomplete, traces)
        result = _answer(planner.solve(Instance(complete, problem), budget=budget), budget, name, incomplete, traces)
        if result is None:
            raise InputError(f"problem '{name}' has no plan in the complete model", file=problem.file or name)
        projected = project_problem(problem, removed)
        trace = make_trace(name, incomplete, projected, result.plan)
        traces.append(replace(trace, dropped=dropped_facts(complete, removed, problem, result.plan)))
    return incomplete, traces


def demonstrated_traces(
    complete: Domain,
    removed: frozenset[str],
    demonstrations: list[tuple[str, Problem, Plan]],
    planner: Planner,
    working_on: Callable[[str], None] | None = None,
    budget: Budget = UNLIMITED,
) -> tuple[Domain, list[Trace]]:
    """Traces from given teacher plans (name, problem, plan), projected onto M~.

    Each plan must be strictly executable and optimal in M* (the paper's assumption 1):
    `planner` proves that no cheaper plan exists. Fixed demonstrations keep a run
    independent of how a planner breaks ties between optimal plans. `working_on` is told the name
    of each before its check. Past `budget`: TracesStopped.
    """
    check_removable(complete, removed, [(n, p) for n, p, _ in demonstrations])
    incomplete = project_domain(complete, removed)
    traces: list[Trace] = []
    for name, problem, plan in demonstrations:
        if working_on is not None:
            working_on(name)
        try:
            budget.check()
            check_demonstration(complete, name, problem, plan, planner, budget)
        except BudgetStop as stop:
            raise TracesStopped(stop.reason, name, incomplete, traces) from None
        trace = make_trace(name, incomplete, project_problem(problem, removed), plan)
        traces.append(replace(trace, dropped=dropped_facts(complete, removed, problem, plan)))
    return incomplete, traces


def check_demonstration(
    complete: Domain, name: str, problem: Problem, plan: Plan, planner: Planner, budget: Budget = UNLIMITED
) -> int:
    """The cost of a teacher's plan in M*; an error unless it is strictly executable and optimal there
    (BudgetStop when `budget` stops the proof)."""
    task = ground(complete, problem)
    steps = [task.action(op, args) for op, args in plan.steps]
    run = execute(task, steps)
    file = plan.file or name
    if run.skipped:
        raise InputError(
            f"the demonstration '{name}' is not executable in the complete model: {_first_skipped(task, plan, run)}",
            file=file,
            line=plan.line_of(run.first_skipped),
        )
    if not run.reaches_goal:
        raise InputError(
            f"the demonstration '{name}' does not reach the goal in the complete model "
            f"(false after the last step: {_false_goals(task, run)})",
            file=file,
        )
    cost = plan_cost(steps)
    cheaper = _stopped(planner.solve(Instance(complete, problem, task=task), bound=cost, budget=budget), budget)
    if cheaper is not None:
        optimum = _stopped(planner.solve(Instance(complete, problem, task=task), budget=budget), budget)
        raise InputError(
            f"the demonstration '{name}' costs {cost}, but the complete model's optimum is "
            f"{optimum.cost if optimum else cheaper.cost}: a teacher's plan must be optimal in M*",
            file=file,
        )
    return cost


def _stopped(outcome: Outcome, budget: Budget):
    """The planner's answer; BudgetStop when the budget stopped it."""
    if outcome.status in (Status.TIME, Status.MEMORY):
        raise BudgetStop(budget.stop_reason() or outcome.detail or outcome.status.value)
    return outcome.answer()
