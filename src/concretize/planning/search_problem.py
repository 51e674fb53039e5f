"""The planner's view of a ground task, shared by every search on bitset states.

`SearchProblem` holds parallel lists of masks and costs, one entry per action, cheap
to copy and patch (model-space edits add bits to them); heuristics are built on it.
`path_to` reads a plan back from the parent pointers a search keeps; `bit_indices`
lists the facts of a mask.
"""

from __future__ import annotations

from collections.abc import Hashable
from dataclasses import dataclass

from concretize.planning.grounding import Task


def bit_indices(mask: int) -> list[int]:
    """The indices of the set bits of `mask`, lowest first."""
    out = []
    while mask:
        low = mask & -mask
        out.append(low.bit_length() - 1)
        mask ^= low
    return out


@dataclass
class SearchProblem:
    """Masks and costs of a ground task, one entry per action."""

    n_facts: int
    init: int
    goal: int
    goal_neg: int
    pre: list[int]
    neg: list[int]
    add: list[int]
    delete: list[int]
    cost: list[int]

    @classmethod
    def from_task(cls, task: Task) -> SearchProblem:
        acts = task.actions
        return cls(
            n_facts=len(task.facts),
            init=task.init,
            goal=task.goal,
            goal_neg=task.goal_neg,
            pre=[a.pre for a in acts],
            neg=[a.pre_neg for a in acts],
            add=[a.add for a in acts],
            delete=[a.delete for a in acts],
            cost=[a.cost for a in acts],
        )

    def restricted(self, keep: list[int]) -> SearchProblem:
        return SearchProblem(
            self.n_facts,
            self.init,
            self.goal,
            self.goal_neg,
            [self.pre[i] for i in keep],
            [self.neg[i] for i in keep],
            [self.add[i] for i in keep],
            [self.delete[i] for i in keep],
            [self.cost[i] for i in keep],
        )


def path_to(state: Hashable, parent: dict) -> list[int]:
    """The actions from the start to `state`, read back from `parent[s] = (predecessor, action)`."""
    plan = []
    while state in parent:
        state, action = parent[state]
        plan.append(action)
    plan.reverse()
    return plan
