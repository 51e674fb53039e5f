"""The registry of model-search methods: one module per method, one line here per method.

A method module defines `METHOD`, a `base.SearchMethod`: its name, the report's name for it,
whether it tests one trace at a time, and its search, a function of the shared
`context.SearchContext` (the model test, its cache, the budgets, progress and stats) that
returns the passing models' keys. The settings, the command line, the bench runner and the
report read the methods from here; a new method is a new module and its line below.
This module imports nothing, so that the command line's choices and help cost no search.
"""

from __future__ import annotations

from functools import cache
from importlib import import_module
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from concretize.learning.methods.base import SearchMethod

# name (--method, LearnSettings.method, the records) -> (its module here, its words in --method's help)
METHODS: dict[str, tuple[str, str]] = {
    "bf": ("brute_force", "brute force"),
    "ss": ("sample_based", "sample-based search"),
    "os": ("online", "online search"),
}


@cache
def search_method(name: str) -> SearchMethod:
    """The registered method called `name`; ValueError naming the known ones if there is none."""
    if name not in METHODS:
        raise ValueError(f"unknown method '{name}' (choose one of: {', '.join(METHODS)})")
    method = import_module(f"concretize.learning.methods.{METHODS[name][0]}").METHOD
    if method.name != name:
        raise ValueError(f"the module of method '{name}' defines '{method.name}'")
    return method


def search_methods() -> tuple[SearchMethod, ...]:
    """Every registered method, in the registry's order."""
    return tuple(search_method(n) for n in METHODS)
