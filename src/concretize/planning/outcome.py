"""What a planner call answers (`Outcome`, its `Status`) and the resources it may use (`Budget`).

Every planner (builtin A*, Fast Downward, SymK, the portfolio) answers a call with an
`Outcome`: a plan, a proof that there is none (below the bound, if one was given), or
a stop (time, memory, an unsupported task). Only `PLAN` and `NONE` are answers; a
stopped search proves nothing, and `Outcome.answer()` raises on it rather than
returning "no plan".
"""

from __future__ import annotations

import math
import resource
import time
from dataclasses import dataclass
from enum import Enum

from concretize.errors import PlannerError, SettingError
from concretize.strips.plans import Plan, Step


class Status(Enum):
    """How a planner call ended."""

    PLAN = "plan found"
    NONE = "proven none below the bound"  # without a bound: the task is unsolvable
    TIME = "stopped by time"
    MEMORY = "stopped by memory"
    UNSUPPORTED = "unsupported"


@dataclass(frozen=True)
class PlanResult:
    """A plan with its cost (in the instance's cost model)."""

    steps: tuple[Step, ...]
    cost: int

    @property
    def plan(self) -> Plan:
        return Plan(self.steps)


class PlannerLimit(PlannerError):
    """A planner stopped at its time or memory limit (`reason` says which): no answer."""

    def __init__(self, reason: str, planner: str = "the planner") -> None:
        super().__init__(f"{planner} stopped: {reason}")
        self.reason = reason
        self.planner = planner


@dataclass(frozen=True)
class Outcome:
    """A planner call's result: its status, the plan when one was found, and what it cost."""

    status: Status
    found: PlanResult | None = None
    planner: str = ""
    expanded: int = 0  # states expanded (0 where the engine does not report them, e.g. SymK)
    seconds: float = 0.0
    detail: str = ""  # why it stopped, in words (a stop or an unsupported task)

    def __post_init__(self) -> None:
        if (self.status is Status.PLAN) != (self.found is not None):
            raise ValueError(f"an outcome {self.status.value!r} with plan {self.found!r}")

    @property
    def stopped(self) -> bool:
        """Whether the call gave no answer (a limit or an unsupported task)."""
        return self.status not in (Status.PLAN, Status.NONE)

    def answer(self) -> PlanResult | None:
        """The plan, or None when it is proved that there is none; raises when the call stopped."""
        if self.status in (Status.TIME, Status.MEMORY):
            raise PlannerLimit(self.detail or self.status.value, self.planner or "the planner")
        if self.status is Status.UNSUPPORTED:
            raise PlannerError(f"{self.planner or 'the planner'} cannot solve this task: {self.detail}")
        return self.found


class BudgetStop(Exception):
    """A command's work stopped at its time or memory limit (`reason` says which, in words)."""

    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


def check_time_limit(time_limit: float | None, setting: str = "time_limit") -> None:
    """Raise a `SettingError` unless `time_limit` is None or positive and finite: the one check of every command's
    time limit (a budget of `inf` seconds is no budget, and JSON cannot hold it)."""
    if time_limit is not None and not (math.isfinite(time_limit) and time_limit > 0):
        raise SettingError(setting, f"must be positive and finite, got {time_limit:g}")


def peak_memory_mib() -> float:
    """Peak resident memory of this process in MiB."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


@dataclass(frozen=True)
class Budget:
    """The time and memory a planner call may use: one object for every backend.

    `deadline` is a `time.perf_counter()` value; `memory_mib` bounds the in-process
    search by this process's peak resident memory and a compiled engine by its
    address space (so that it stops with "out of memory" instead of swapping).
    """

    deadline: float | None = None
    memory_mib: int | None = None
    seconds: float | None = None  # the time limit the deadline was set from (for messages)

    @classmethod
    def within(cls, seconds: float | None = None, memory_mib: int | None = None) -> Budget:
        """A budget of `seconds` from now (None: no limit)."""
        return cls(None if seconds is None else time.perf_counter() + seconds, memory_mib, seconds)

    def seconds_left(self) -> float | None:
        """Seconds until the deadline (never below 0.01), None without one."""
        return None if self.deadline is None else max(0.01, self.deadline - time.perf_counter())

    def exceeded(self) -> tuple[Status, str] | None:
        """(TIME or MEMORY, why) if this process is past the budget, else None."""
        if self.deadline is not None and time.perf_counter() > self.deadline:
            return Status.TIME, "its deadline passed"
        if self.memory_mib is not None and peak_memory_mib() > self.memory_mib:
            return Status.MEMORY, f"memory limit of {self.memory_mib} MiB"
        return None

    def check(self) -> None:
        """Raise `BudgetStop` if this process is past the budget."""
        reason = self.stop_reason()
        if reason is not None:
            raise BudgetStop(reason)

    def stop_reason(self) -> str | None:
        """Which limit this process is past, in words ("time limit of 5 s"), or None."""
        hit = self.exceeded()
        if hit is None:
            return None
        if hit[0] is Status.MEMORY:
            return f"memory limit of {self.memory_mib} MiB"
        return f"time limit of {self.seconds:g} s" if self.seconds is not None else "time limit"


UNLIMITED = Budget()
