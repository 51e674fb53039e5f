"""Seeded, deterministic problem generators for the benchmark domains (paper IV), read from the registry.

Each benchmark domain is a module of `domains` (its M*, generator, kinds and configurations);
this module is how the rest of the harness asks for them. Rovers and Gold-miner are IPC
domains shipped in the package (`concretize/data/ipc`, provenance in its SOURCES.md;
`$CONCRETIZE_IPC_DIR` points elsewhere); packing is the paper's domain, also embedded; the
foreign suite's domains are in `data/foreign`.

Every generator builds problems that are solvable in the complete model by
construction (and the tests check it with the planner): small (1-2 rovers and 3-5
waypoints; 3x3 and 3x4 grids; 2-4 items in 2-4 boxes), of several kinds, so that the
optimal plans take well under a second. The same (benchmark, seed, count, kinds)
always gives the same problems: all randomness comes from one `random.Random(seed)`.
"""

from __future__ import annotations

import random
from collections.abc import Sequence
from functools import cache
from itertools import cycle

from concretize.evaluation.domains import PAPER_NAMES, benchmark_domain
from concretize.strips.model import Domain, Problem

BENCHMARKS = PAPER_NAMES  # the paper's domains (`suggest --generate` draws from these)


@cache
def complete_domain(benchmark: str) -> Domain:
    """The complete model M* of a benchmark."""
    return benchmark_domain(benchmark).load()


def kinds(benchmark: str) -> tuple[str, ...]:
    """The kinds of problem the benchmark's generator makes."""
    return benchmark_domain(benchmark).kinds


def problem_stream(benchmark: str, seed: int | str, kind_order: Sequence[str] | None = None, prefix: str = "p"):
    """An endless stream of (kind, problem) named `{prefix}{k}`, cycling through `kind_order`."""
    domain = benchmark_domain(benchmark)
    make, all_kinds = domain.generate, domain.kinds
    for k in kind_order or all_kinds:
        if k not in all_kinds:
            raise ValueError(f"unknown {benchmark} problem kind '{k}' (choose from: {', '.join(all_kinds)})")
    rng = random.Random(seed)
    for number, kind in enumerate(cycle(kind_order or all_kinds), start=1):
        yield kind, make(rng, f"{prefix}{number:02d}", kind)


def generate(benchmark: str, seed: int, count: int, kind_order: Sequence[str] | None = None) -> list[Problem]:
    """`count` problems of the benchmark, deterministic in `seed`, cycling through the kinds."""
    stream = problem_stream(benchmark, seed, kind_order)
    return [next(stream)[1] for _ in range(count)]
