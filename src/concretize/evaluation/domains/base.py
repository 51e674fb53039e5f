"""What a benchmark domain module defines: its `BenchmarkDomain` and its `Configuration`s.

A configuration names a benchmark domain, the removed predicates, a seed, how many teacher
traces and held-out test problems it has, and the learning settings (`configs` draws its
problems and checks it). `problem`, `ipc_domain` and `foreign_domain` are what the domain
modules share: a problem with its objects in the reader's order, and the shipped PDDL files.
"""

from __future__ import annotations

import os
import re
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from random import Random

from concretize.data import data_path
from concretize.learning.settings import LearnSettings
from concretize.strips.model import Atom, Domain, Problem, TypedName
from concretize.strips.pddl_io import domain_to_pddl, parse_domain, parse_domain_text

IPC_ENV = "CONCRETIZE_IPC_DIR"
HAND = "the free hand (handempty, empty-ferry, handsfree) holds in every initial state"  # a waiver of three domains
Generator = Callable[[Random, str, str], Problem]  # (seeded rng, problem name, kind) -> a problem of M*


@dataclass(frozen=True)
class Configuration:
    """One row of the benchmark: a domain with some predicates removed, its problems and settings."""

    name: str
    benchmark: str
    removed: tuple[str, ...]
    seed: int
    traces: int
    tests: int
    max_arity: int = 2
    max_changes: int = 4
    init_facts: int = 0
    trace_kinds: tuple[str, ...] = ()  # kinds of the trace problems, cycled; () = every kind
    test_kinds: tuple[str, ...] = ()
    trace_gaps: tuple[int, ...] = (1,)  # per trace, cycled: how much cheaper it must be without its predicate
    waiver: str = ""  # why the configuration departs from the paper's removal property

    @property
    def max_predicates(self) -> int:
        return len(self.removed)

    @property
    def complete(self) -> Domain:
        from concretize.evaluation.generators import complete_domain

        return complete_domain(self.benchmark)

    @property
    def incomplete(self) -> Domain:
        from concretize.traces.projection import project_domain

        return project_domain(self.complete, frozenset(self.removed))

    def settings(self, method: str = "ss", **overrides) -> LearnSettings:
        """The configuration's learning settings for `method`; `overrides` set budgets, planner, ..."""
        values = {
            "method": method,
            "max_arity": self.max_arity,
            "max_predicates": self.max_predicates,
            "max_changes": self.max_changes,
            "init_facts": self.init_facts,
        }
        return LearnSettings(**{**values, **overrides})


@dataclass(frozen=True)
class BenchmarkDomain:
    """A benchmark domain: M*, its seeded problem generator, and its configurations."""

    name: str  # as configurations and records name it
    origin: str  # where M* comes from: "IPC", "PDDLGym" or "paper"
    display: str  # as the report names it
    load: Callable[[], Domain]  # reads the complete model M* (complete_domain caches it)
    generate: Generator
    kinds: tuple[str, ...]  # the problem kinds of the generator, in the order a stream cycles through them
    max_cost: int  # the costliest teacher plan a configuration's problems may have
    configurations: tuple[Configuration, ...] = ()

    def __post_init__(self) -> None:
        # What can be checked without reading M*: each configuration is of this domain, with its kinds.
        for c in self.configurations:
            if c.benchmark != self.name:
                raise ValueError(f"configuration {c.name} is of {c.benchmark}, listed under {self.name}")
            unknown = sorted(set(c.trace_kinds + c.test_kinds) - set(self.kinds))
            if unknown:
                raise ValueError(f"configuration {c.name}: unknown {self.name} problem kind(s) {', '.join(unknown)}")


def problem(name: str, domain: str, objects: dict[str, list[str]], init: set[Atom], goal: list[Atom]) -> Problem:
    """A problem with its objects sorted by name (as the PDDL reader keeps them)."""
    typed = sorted((TypedName(o, (t,)) for t, names in objects.items() for o in names), key=lambda o: o.name)
    return Problem(name, domain, tuple(typed), frozenset(init), tuple(goal))


def ipc_dir() -> Path:
    """The directory of the IPC domains: `$CONCRETIZE_IPC_DIR` if set, else the package's own copies."""
    if os.environ.get(IPC_ENV):
        return Path(os.environ[IPC_ENV])
    return data_path("ipc")


def foreign_domain(benchmark: str, pddlgym: bool = False) -> Domain:
    """The complete model M* of a foreign benchmark: an IPC domain of the corpus (`data/ipc/<benchmark>`, the
    one copy of the IPC files), or with `pddlgym` a PDDLGym domain of `data/foreign/<benchmark>`.

    PDDLGym writes its actions as predicates too (the `; (:actions ...)` line lists them) and
    requires them in the preconditions: they stand for the agent's choice, not for facts of
    the world, so they are dropped.
    """
    path = data_path("foreign" if pddlgym else "ipc", benchmark, "domain.pddl")
    parsed = parse_domain(path)
    if not pddlgym:
        return parsed
    listed = re.search(r";\s*\(:actions([^)]*)\)", path.read_text())
    literals = set(listed.group(1).split()) if listed else set()
    operators = tuple(
        replace(op, pre=tuple(a for a in op.pre if a.predicate not in literals)) for op in parsed.operators
    )
    stripped = replace(
        parsed, predicates=tuple(p for p in parsed.predicates if p.name not in literals), operators=operators
    )
    return parse_domain_text(domain_to_pddl(stripped), f"{path} (action literals dropped)")
