"""Benchmark configurations like the paper's Table 1: what is removed, which problems, which settings.

A configuration (`domains.base.Configuration`) names a benchmark domain (`domains`), the removed
predicates, a seed, how many teacher traces and held-out test problems it has, and
the learning settings. Its problems come from the domain's generator: the traces from
one stream seeded with the seed whose kinds cycle through `trace_kinds`, trace k being
the next problem of the stream that passes trace k's filter; the tests likewise from a
second stream (`test_kinds`). The filters:

* trace k must show the removed predicate `removed[k % len(removed)]` at work: a step
  of the teacher's plan requires it, and without it the optimal cost is at least
  `trace_gaps[k]` lower than in M* (a gap of 0 admits any problem, e.g. one where a tool
  is not used, which rules out models that require it), so every removed predicate
  fails M~ in some trace (a gap of 2 for holds-bomb, say, makes the teacher fetch a
  second bomb, which shows that detonating deletes it);
* a test problem must make the removed set matter: the optimal cost in M~ is below the
  one in M*, so every default plan (optimal in M~) fails in M* (a plan that reaches the
  goal under GE costs at least the optimum of M*);
* plans are short (the domain's `max_cost`), problems are pairwise distinct, tests are not traces.

Removed predicates are the paper's kind (`paper_removable`): added by one action,
required by another, absent from the initial states (and never in a goal). In packing
those are box_open, holding and on_top; the paper's own motivating predicate
not_fragile is static and true in initial states, so its configuration waives the
property (`waiver`) and lets learning add one start fact per trace (`init_facts=1`),
with traces whose teacher stacks on a single sturdy item.

`CONFIGS` are the paper's rows (the suite `paper`); `FOREIGN` are the rows of the foreign
suite, on public domains the paper never used (issue 21). Each domain's rows are in its module
of `domains`, as named fields.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass

from concretize.evaluation.domains import FOREIGN_NAMES, PAPER_NAMES, benchmark_domain, benchmark_domains
from concretize.evaluation.domains.base import Configuration
from concretize.evaluation.generators import problem_stream
from concretize.learning.modelspace import ModelKey, ModelSpace, model_key
from concretize.planning.backends import BuiltinPlanner, Instance, Planner
from concretize.strips.model import Domain, Problem
from concretize.traces.projection import project_domain, project_problem

MAX_DRAWS = 400


def paper_removable(domain: Domain, problems: Iterable[Problem]) -> tuple[str, ...]:
    """Predicates added by one operator and required by another, in no initial state and no goal."""
    problems = list(problems)
    in_problems = {a.predicate for p in problems for a in (*p.init, *p.goal, *p.goal_neg)}
    result = []
    for pred in domain.predicates:
        adders = {op.name for op in domain.operators if any(a.predicate == pred.name for a in op.add)}
        users = {op.name for op in domain.operators if any(a.predicate == pred.name for a in op.pre)}
        if any(a != u for a in adders for u in users) and pred.name not in in_problems:
            result.append(pred.name)
    return tuple(result)


def true_model_key(complete: Domain, removed: Iterable[str], space: ModelSpace) -> ModelKey:
    """The canonical key of M* itself in the model space of M~: each removed predicate's edits."""
    return model_key(space, complete, removed)


@dataclass(frozen=True)
class Instances:
    """A configuration's problems: the teacher's (traces) and the held-out test problems."""

    traces: list[tuple[str, Problem]]
    tests: list[tuple[str, Problem]]


class _Selector:
    """Draws the problems that pass a configuration's filters."""

    def __init__(self, config: Configuration, planner: Planner) -> None:
        self.config = config
        self.planner = planner
        self.complete = config.complete

    def matters(self, problem: Problem, removed: frozenset[str], gap: int, used: bool) -> bool:
        """Whether M* solves `problem` within MAX_COST, if `used` by a plan with a step that
        requires a predicate of `removed`, and the optimum without them is `gap` cheaper."""
        teacher = self.planner.solve(Instance(self.complete, problem)).answer()
        if teacher is None or teacher.cost > benchmark_domain(self.config.benchmark).max_cost:
            return False
        required = {a.predicate for op, _ in teacher.steps for a in self.complete.operator(op).pre}
        if used and not required & removed:
            return False
        if gap == 0:
            return True
        projected = self.planner.solve(
            Instance(project_domain(self.complete, removed), project_problem(problem, removed))
        ).answer()
        return projected is not None and projected.cost <= teacher.cost - gap

    def pick(self, stream: Iterator[tuple[str, Problem]], removed: frozenset[str], taken: set, **filters) -> Problem:
        for _ in range(MAX_DRAWS):
            _, problem = next(stream)
            key = (problem.objects, problem.init, problem.goal)
            if key not in taken and self.matters(problem, removed, **filters):
                taken.add(key)
                return problem
        raise RuntimeError(f"configuration {self.config.name}: no problem in {MAX_DRAWS} draws passes {filters}")


def instances(config: Configuration, planner: Planner | None = None) -> Instances:
    """The configuration's trace and test problems: deterministic in its seed (and in the
    planner's choice among optimal plans, which the `used` filter looks at)."""
    sel = _Selector(config, planner or BuiltinPlanner())
    taken: set = set()
    stream = problem_stream(config.benchmark, config.seed, config.trace_kinds or None, prefix="t")
    traces = []
    for k in range(config.traces):
        target = frozenset({config.removed[k % len(config.removed)]})
        gap = config.trace_gaps[k % len(config.trace_gaps)]
        traces.append(sel.pick(stream, target, taken, gap=gap, used=gap > 0))
    stream = problem_stream(config.benchmark, f"{config.seed}/tests", config.test_kinds or None, prefix="test")
    tests = [sel.pick(stream, frozenset(config.removed), taken, gap=1, used=False) for _ in range(config.tests)]
    return Instances([(p.name, p) for p in traces], [(p.name, p) for p in tests])


def check_configuration(config: Configuration, problems: Iterable[Problem]) -> None:
    """Raise ValueError unless the removed predicates have the paper's property in `problems`
    (or the configuration says why not) and the settings can express the true model."""
    complete = config.complete
    removable = paper_removable(complete, problems)
    off = [p for p in config.removed if p not in removable]
    if off and not config.waiver:
        raise ValueError(f"{config.name}: {', '.join(off)} not added by one action, required by another, never initial")
    if off and config.init_facts < 1:
        raise ValueError(f"{config.name}: predicates in initial states need init_facts >= 1")
    space = ModelSpace(config.incomplete, config.max_arity)
    key = true_model_key(complete, config.removed, space)
    if max(arity for arity, _ in key) > config.max_arity:
        raise ValueError(f"{config.name}: max_arity {config.max_arity} is below the removed predicates' arity")
    if sum(len(edits) for _, edits in key) > config.max_changes:
        raise ValueError(f"{config.name}: max_changes {config.max_changes} is below the true model's edits")


# The rows of the paper's suite and of the foreign suite, in the registry's order of domains (each domain
# module holds its own rows).
CONFIGS: tuple[Configuration, ...] = tuple(c for d in benchmark_domains(PAPER_NAMES) for c in d.configurations)
FOREIGN: tuple[Configuration, ...] = tuple(c for d in benchmark_domains(FOREIGN_NAMES) for c in d.configurations)


def configuration(name: str) -> Configuration:
    """The configuration called `name` (of the paper's CONFIGS or of FOREIGN)."""
    for c in (*CONFIGS, *FOREIGN):
        if c.name == name:
            return c
    raise KeyError(f"no configuration '{name}' (known: {', '.join(c.name for c in (*CONFIGS, *FOREIGN))})")
