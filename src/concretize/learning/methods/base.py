"""What a search-method module defines: its `SearchMethod`."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from concretize.learning.methods.context import SearchContext
    from concretize.learning.modelspace import ModelKey
    from concretize.learning.settings import LearnSettings
    from concretize.learning.stats import LearnStats


def no_stats(stats: LearnStats, settings: LearnSettings) -> dict:
    """A method that adds nothing of its own to the manifest's stats."""
    return {}


@dataclass(frozen=True)
class SearchMethod:
    """A model-search method: `search` returns the keys of the passing models of the first passing cost.

    `search` works on a `SearchContext`: it tests models (`test`, `test_once`, `passes`), checks the
    budgets (`check_budget`: planning.outcome's `BudgetStop`, the one stop of every search), reports
    progress and keeps the passing models of the cost under way in `found` (a budget stop returns those).
    """

    name: str  # as settings, manifests and records name it
    display: str  # as the report names it
    search: Callable[[SearchContext], list[ModelKey]]
    # Whether it tests one trace at a time: a candidate's failed trace is an earlier one it fails (not one set
    # aside), and the relaxations that judge every trace at once (--unjustified, ...) do not apply.
    online: bool = False
    stats: Callable[[LearnStats, LearnSettings], dict] = no_stats  # its own fields of the manifest's stats
