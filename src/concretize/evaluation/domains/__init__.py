"""The registry of benchmark domains: one module per domain, one line here per module.

A domain module (`rovers.py`, ...) defines `DOMAIN`, a `base.BenchmarkDomain`: its name, the
report's name for it, how to read its complete model M*, its seeded problem generator and the
generator's problem kinds, the longest plan its configurations admit, and its configurations
(the rows of the benchmark, each a `base.Configuration`). The command line, the bench runner
and the report read the domains from here; a new domain is a new module and its line below.
The name of a domain is its module's name with `-` for `_`.
"""

from __future__ import annotations

from functools import cache
from importlib import import_module
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from concretize.evaluation.domains.base import BenchmarkDomain

# The paper's domains (section IV.A; the suite `paper`, `suggest --generate`), in the report's order.
PAPER = (
    "rovers",
    "gold_miner",
    "packing",
)
# The foreign suite's public domains, which the paper never used (the suite `foreign`), one or two removed predicates
# per configuration. A second configuration of a domain often has traces of one kind only (`blocks-hold-tower`,
# `logistics-in-truck`, ...) and tests of every kind: the traces then do not show every constraint.
FOREIGN = (
    "blocksworld",
    "gripper",
    "ferry",
    "logistics",
    "miconic",
    "driverlog",
    "satellite",
    "spanner",
    "childsnack",
    "grid",
    "doors",
    "searchandrescue",
)

PAPER_NAMES = tuple(m.replace("_", "-") for m in PAPER)
FOREIGN_NAMES = tuple(m.replace("_", "-") for m in FOREIGN)
NAMES = PAPER_NAMES + FOREIGN_NAMES


@cache
def benchmark_domain(name: str) -> BenchmarkDomain:
    """The registered domain called `name`; ValueError naming the known ones if there is none."""
    if name not in NAMES:
        raise ValueError(f"unknown benchmark '{name}' (choose one of: {', '.join(NAMES)})")
    return import_module(f"concretize.evaluation.domains.{name.replace('-', '_')}").DOMAIN


def benchmark_domains(names: tuple[str, ...] = NAMES) -> tuple[BenchmarkDomain, ...]:
    """The registered domains (of `names`), in the registry's order."""
    return tuple(benchmark_domain(n) for n in names)
