"""Benchmark suites: which configurations, which methods, which budgets."""

from __future__ import annotations

from dataclasses import dataclass

from concretize.errors import InputError
from concretize.evaluation import SUITE_METHODS, TEACH
from concretize.evaluation.configs import CONFIGS, Configuration
from concretize.learning.settings import LearnSettings

METHODS = SUITE_METHODS


@dataclass(frozen=True)
class Suite:
    """A set of (configuration, method) runs with their default budgets."""

    name: str
    configurations: tuple[str, ...]
    methods: tuple[str, ...] = METHODS
    time_limit: float = 600.0  # per method, seconds (the paper's timeouts are dashes)
    plan_time_limit: float = 60.0  # per robust plan
    max_tests: int | None = None  # held-out problems per configuration (None: the configuration's count)
    fig2: bool = True  # also learn with the first k traces, k = 1..n (SS), for Fig. 2


SUITES: dict[str, Suite] = {
    # Every configuration of configs.py with the paper's 10-minute limit per method, and its teaching curve.
    "paper": Suite("paper", tuple(c.name for c in CONFIGS)),
    # A few one-predicate rows with small budgets, for CI: under 3 minutes on 2 cores.
    "quick": Suite(
        "quick",
        ("rovers-soil", "miner-gold", "packing-box", "packing-fragile"),
        time_limit=20.0,
        plan_time_limit=10.0,
        methods=("bf", "ss", "os"),
        max_tests=3,
        fig2=False,
    ),
    # The teaching curves (`suggest` against each configuration's own order) of the 1- and 2-predicate rows.
    "teaching": Suite("teaching", tuple(c.name for c in CONFIGS if len(c.removed) <= 2), (TEACH,)),
}


def method_settings(config: Configuration, method: str, **overrides) -> LearnSettings:
    """The learning settings of a suite's method: `os-paper` is OS without the restart on a dead end."""
    if method == "os-paper":
        return config.settings("os", pure_os=True, **overrides)
    return config.settings(method, **overrides)


def suite(name: str) -> Suite:
    """The suite called `name`."""
    if name not in SUITES:
        raise InputError(f"unknown suite '{name}' (choose one of: {', '.join(SUITES)})")
    return SUITES[name]
