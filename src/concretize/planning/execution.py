"""Plan execution on a ground task: generous (GE) and strict semantics.

Under generous execution (the paper's transition function) an action whose
precondition does not hold leaves the state unchanged; under strict semantics
the plan fails at that step. Effects apply as (s minus Del) plus Add.
"""

from __future__ import annotations

from dataclasses import dataclass

from concretize.planning.grounding import GroundAction, Task


def applicable(state: int, action: GroundAction) -> bool:
    return state & action.pre == action.pre and not state & action.pre_neg


def successor(state: int, action: GroundAction) -> int:
    """The state after applying `action` (assumed applicable)."""
    return (state & ~action.delete) | action.add


def step_ge(state: int, action: GroundAction) -> int:
    """The generous-execution transition: inapplicable actions change nothing."""
    if state & action.pre == action.pre and not state & action.pre_neg:
        return (state & ~action.delete) | action.add
    return state


@dataclass(frozen=True)
class Execution:
    """The outcome of running a plan: its states and the steps that were not applicable."""

    states: tuple[int, ...]
    skipped: tuple[int, ...]
    reaches_goal: bool

    @property
    def final(self) -> int:
        return self.states[-1]

    @property
    def strictly_valid(self) -> bool:
        return self.reaches_goal and not self.skipped

    @property
    def first_skipped(self) -> int | None:
        return self.skipped[0] if self.skipped else None


def execute(task: Task, plan: list[GroundAction], init: int | None = None) -> Execution:
    """Run `plan` under GE from `init` (default: the task's initial state)."""
    state = task.init if init is None else init
    states = [state]
    skipped = []
    for i, a in enumerate(plan):
        if state & a.pre == a.pre and not state & a.pre_neg:
            state = (state & ~a.delete) | a.add
        else:
            skipped.append(i)
        states.append(state)
    return Execution(tuple(states), tuple(skipped), task.is_goal(state))


def reaches_goal(task: Task, plan: list[GroundAction], init: int | None = None) -> bool:
    """C1, plan validity under GE: the goal holds after executing `plan`."""
    state = task.init if init is None else init
    for a in plan:
        if state & a.pre == a.pre and not state & a.pre_neg:
            state = (state & ~a.delete) | a.add
    return task.is_goal(state)


def unjustified_step(task: Task, plan: list[GroundAction], init: int | None = None) -> int | None:
    """C2: the first positive-cost step whose removal still reaches the goal, or None.

    The run of the plan without step i starts from the state before step i, so
    the prefix states are computed once.
    """
    run = execute(task, plan, init)
    for i, a in enumerate(plan):
        if a.cost <= 0:
            continue
        if reaches_goal(task, plan[i + 1 :], run.states[i]):
            return i
    return None


def plan_cost(plan: list[GroundAction]) -> int:
    return sum(a.cost for a in plan)


def unmet_preconditions(task: Task, operator: str, args: tuple[str, ...], state: int) -> list[str]:
    """The precondition literals of `(operator args)` that fail in `state`, as PDDL text."""
    op = task.domain.operator(operator)
    binding = dict(zip(op.parameter_names, args, strict=True))
    true = set(task.atoms_of(state)) | task.static_true
    unmet = [str(a.substitute(binding)) for a in op.pre if a.substitute(binding) not in true]
    unmet += [f"(not {a.substitute(binding)})" for a in op.pre_neg if a.substitute(binding) in true]
    for left, right, equal in op.equalities:
        lv, rv = binding.get(left, left), binding.get(right, right)
        if (lv == rv) != equal:
            unmet.append(f"(= {lv} {rv})" if equal else f"(not (= {lv} {rv}))")
    return unmet
