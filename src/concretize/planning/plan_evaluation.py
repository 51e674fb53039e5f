"""Judging a plan in the true model M*: success under GE and strict semantics, cost."""

from __future__ import annotations

from dataclasses import asdict, dataclass

from concretize.planning.backends import Instance, Planner
from concretize.planning.execution import execute, plan_cost, unmet_preconditions
from concretize.planning.grounding import ground
from concretize.planning.outcome import UNLIMITED, Budget, Status
from concretize.strips.model import Domain, Problem
from concretize.strips.plans import Plan, format_step


@dataclass(frozen=True)
class PlanEvaluation:
    """How a plan fares in a model: GE and strict success, first failure, costs."""

    success_ge: bool
    success_strict: bool
    cost: int
    optimal_cost: int | None
    failed_step: int | None = None  # 1-based, first step not applicable (strict semantics)
    failed_action: str | None = None
    unmet: tuple[str, ...] = ()
    optimum_stopped: str | None = None  # the limit that stopped the search for the optimum (then unknown)

    @property
    def cost_increase(self) -> int | None:
        """The cost above the optimum, for a plan that reaches the goal (GE); None otherwise: a plan
        that does not reach it is no cheaper for having fewer steps."""
        if not self.success_ge or self.optimal_cost is None:
            return None
        return self.cost - self.optimal_cost

    def to_json(self) -> dict:
        d = asdict(self)
        d["unmet"] = list(self.unmet)
        d["cost_increase"] = self.cost_increase
        if self.optimum_stopped is None:
            del d["optimum_stopped"]
        return d


def evaluate_plan(
    domain: Domain, problem: Problem, plan: Plan, planner: Planner | None = None, budget: Budget = UNLIMITED
) -> PlanEvaluation:
    """Execute `plan` in (domain, problem); with a planner, also find the optimal cost (unknown, and
    `optimum_stopped` set, when `budget` stops that search)."""
    task = ground(domain, problem)
    steps = [task.action(op, args) for op, args in plan.steps]
    run = execute(task, steps)
    optimal, stopped = None, None
    if planner is not None:
        outcome = planner.solve(Instance(domain, problem, task=task), budget=budget)
        if outcome.status in (Status.TIME, Status.MEMORY):
            stopped = budget.stop_reason() or outcome.detail or outcome.status.value
        else:
            best = outcome.answer()
            optimal = best.cost if best is not None else None
    failed = run.first_skipped
    return PlanEvaluation(
        success_ge=run.reaches_goal,
        success_strict=run.strictly_valid,
        cost=plan_cost(steps),
        optimal_cost=optimal,
        failed_step=None if failed is None else failed + 1,
        failed_action=None if failed is None else format_step(plan.steps[failed]),
        unmet=() if failed is None else tuple(unmet_preconditions(task, *plan.steps[failed], run.states[failed])),
        optimum_stopped=stopped,
    )
