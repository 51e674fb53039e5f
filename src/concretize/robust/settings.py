"""The settings of robust planning: how the worlds are made and what bounds the search (docs/spec.md §5).

One set of defaults, beside `learning.settings.LearnSettings`: the command line, the Python API and the
benchmark runner make a `RobustSettings` and `check` it, none resolves a default of its own.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

from concretize.planning.outcome import check_time_limit
from concretize.robust import COMPLETIONS
from concretize.robust.worlds import DEFAULT_CAUTION, DEFAULT_MAX_WORLDS, DEFAULT_SAMPLES, check_world_settings

# The settings whose None (an option not given) means their default; a None planner means no default plan.
_DEFAULTED = ("init_completions", "max_worlds", "samples", "seed", "caution")


@dataclass(frozen=True)
class RobustSettings:
    """The worlds (start-state completions, how many, sampled how, the caution) and the search's budgets."""

    init_completions: str = COMPLETIONS[0]  # start-state completions mu: "learned" (|mu| <= init_facts) or "powerset"
    max_worlds: int = DEFAULT_MAX_WORLDS  # enumerated exactly up to this many, else sampled
    samples: int = DEFAULT_SAMPLES  # worlds drawn beyond max_worlds
    seed: int = 0  # of the sampling
    caution: Fraction | float = DEFAULT_CAUTION  # share of each candidate's weight given to its safe completion
    time_limit: float | None = None  # seconds of the robust search (the worlds drawn within it too)
    memory_limit: int | None = None  # MiB of peak resident memory of the search and the default plan's
    max_expansions: int | None = None
    planner: str | None = "builtin"  # of the default plan (optimal in M~); None: no default plan

    @classmethod
    def given(cls, **options) -> RobustSettings:
        """The settings of `options` as the command line passes them: a world option given as None takes its default."""
        return cls(**{k: v for k, v in options.items() if v is not None or k not in _DEFAULTED})

    def check(self) -> None:
        """Raise `SettingError` on settings out of range."""
        check_world_settings(self.init_completions, self.max_worlds, self.samples, self.caution)
        check_time_limit(self.time_limit)
