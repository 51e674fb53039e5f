"""Benchmark suites: which configurations, which methods, which budgets."""

from __future__ import annotations

import re
from dataclasses import dataclass

from concretize.errors import InputError
from concretize.evaluation import SUITE_METHODS, TEACH
from concretize.evaluation.configs import CONFIGS, FOREIGN, Configuration
from concretize.learning.settings import LearnSettings

METHODS = SUITE_METHODS
# The version of what `Suite.conditions` records; raised when the meaning of a setting or budget changes,
# so that records made under the old meaning run again.
CONDITIONS_VERSION = 1
_WHOLE = re.compile(r"[0-9]+")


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
    memory_limit: int | None = None  # per pair: MiB of peak resident memory while learning (None: no limit)
    planner: str = "builtin"  # every pair's optimal planner: teacher plans, C3, default plans, optima in M*
    shard: Shard | None = None  # run only this slice of the pairs

    def conditions(self) -> dict:
        """What a record of this suite was run under, beside its settings: it is a pair's result only under
        these (a record of the quick suite is not the paper suite's, a timeout at 0.01 s not one at 20 s)."""
        return {
            "version": CONDITIONS_VERSION,
            "suite": self.name,
            "time_limit": self.time_limit,
            "plan_time_limit": self.plan_time_limit,
            "memory_limit": self.memory_limit,
            "max_tests": self.max_tests,
            "fig2": self.fig2,
            "planner": self.planner,
        }

    def pairs(self) -> list[tuple[str, str]]:
        """The (configuration, method) pairs in the order they run: every configuration's other methods first,
        BF (the slowest, often a timeout) last; with a shard, only its slice."""
        order = sorted(self.methods, key=lambda m: m == "bf")
        every = [(c, m) for m in order for c in self.configurations]
        return self.shard.of(every) if self.shard else every


@dataclass(frozen=True)
class Shard:
    """The `index`-th of `count` slices of a suite (1-based): every `count`-th pair from the `index`-th on.

    Dealt like cards, so each slice gets its share of the slow BF pairs; the slices depend
    only on the suite's configurations and methods, never on a results file.
    """

    index: int
    count: int

    def of(self, pairs: list) -> list:
        return pairs[self.index - 1 :: self.count]

    def __str__(self) -> str:
        return f"{self.index}/{self.count}"


def parse_shard(text: str) -> Shard:
    """`I/N` (1 <= I <= N) as a Shard; anything else is an InputError saying what is wrong."""
    index, slash, count = text.strip().partition("/")
    if not slash or not _WHOLE.fullmatch(index.strip()) or not _WHOLE.fullmatch(count.strip()):  # '²' isdigit()
        raise InputError(f"--shard must be I/N with whole numbers, e.g. 2/5 (the 2nd of 5 slices), got '{text}'")
    shard = Shard(int(index), int(count))
    if shard.count < 1:
        raise InputError(f"--shard {text}: the number of slices N must be at least 1")
    if not 1 <= shard.index <= shard.count:
        raise InputError(f"--shard {text}: the slice I must be between 1 and N = {shard.count}")
    return shard


SUITES: dict[str, Suite] = {
    # Every configuration of the paper's domains (configs.CONFIGS), the paper's 10 minutes per method, teaching curves.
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
    # Public domains the paper never used (issue 21): SS and OS, 2 minutes per method, no Fig. 2.
    "foreign": Suite(
        "foreign",
        tuple(c.name for c in FOREIGN),
        methods=("ss", "os"),
        time_limit=120.0,
        plan_time_limit=60.0,
        fig2=False,
    ),
    # The teaching curves (`suggest` against each configuration's own order) of the 1- and 2-predicate rows.
    "teaching": Suite("teaching", tuple(c.name for c in CONFIGS if len(c.removed) <= 2), (TEACH,)),
}


def pair_settings(config: Configuration, method: str, suite: Suite) -> LearnSettings:
    """The learning settings a suite's pair runs with (and its record is keyed by, `runner.ran_under`)."""
    return method_settings(
        config, method, time_limit=suite.time_limit, memory_limit=suite.memory_limit, planner=suite.planner
    )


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
