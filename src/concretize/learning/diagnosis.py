"""Why a complete search found no candidate: the trace and step that no model within the bounds
explains, and the options that would widen the search.

First the traces that M* itself explains only with more start facts of the removed
predicates than `--init-facts` lets a model assume (the trace directory's record,
dropped.py; another model may need fewer); then one of:

1. one trace on its own has no model within the bounds (each trace that M~ fails is
   searched alone, SS, in a small time budget), and then M~'s failure on it is the step no
   model repairs;
2. every trace alone has a model but no model explains them together (or the budget ran
   out first): M~'s failures.

OS names the trace its online search ended at.

Before any search, noise.py names what no model explains in a trace alone (a repeated
step, steps after the goal); `learn` then stops with those findings instead of searching.
"""

from __future__ import annotations

import time
from dataclasses import replace
from itertools import combinations

from concretize.learning.methods import search_method
from concretize.learning.modelspace import CandidateModel, ModelSpace
from concretize.learning.modeltest import Criterion, Failure, FailureKind, ModelTester, TraceContext, reorderings
from concretize.learning.search import search_models
from concretize.learning.settings import TRACE_RELAXATIONS, LearnSettings
from concretize.learning.stats import LearnStats
from concretize.planning.backends import make_planner
from concretize.strips.model import Domain, allows_negative
from concretize.strips.plans import format_step
from concretize.traces.dropped import DroppedFacts
from concretize.traces.teacher import Trace

MAX_ARITY = 4  # LearnSettings.check's bound
ALONE_SECONDS = 30.0  # the budget of every single-trace search together


def why_no_candidate(
    domain: Domain,
    traces: list[Trace],
    settings: LearnSettings,
    stats: LearnStats,
    dropped: dict[str, DroppedFacts] | None = None,
) -> list[str]:
    """Lines that say why the search over `traces` in `domain` (M~) found no candidate, and what to widen."""
    lines, need = _dropped_lines(traces, settings, dropped or {})
    space = ModelSpace(domain, settings.max_arity, settings.negative_edits)
    tester = ModelTester(space, traces, settings.init_facts, make_planner(settings.planner))
    root = CandidateModel(space, ())
    failing = []
    for ctx in tester.contexts:
        outcome = tester.test_trace(root, [], ctx)
        if not outcome.passed:
            failing.append((ctx, outcome.failures[0]))
    if stats.method == "os" and stats.iterations:
        last = stats.iterations[-1].trace
        lines.append(
            f"online search ended at trace '{last}': no candidate of the earlier traces extends to it"
            if settings.pure_os
            else f"online search ended at trace '{last}': no model within the bounds explains it with the traces before"
        )
    bounds = _bounds(settings)
    deadline = time.monotonic() + ALONE_SECONDS
    alone_ok, unexplained = True, None
    singled = traces  # the traces the lines single out (a reordering of one of them may be what explains it)
    for ctx, failure in failing:
        left = deadline - time.monotonic()
        if left <= 0:
            alone_ok = False
            break
        explained = _explained_alone(domain, [ctx.trace], settings, left)
        if explained is False:
            unexplained = (ctx, failure)
            break
        if explained is None:
            alone_ok = False
    if unexplained is not None:
        ctx, failure = unexplained
        singled = [ctx.trace]
        lines.append(f"no model {bounds} explains trace '{ctx.trace.name}' even alone: in M~ {_describe(ctx, failure)}")
    else:
        if failing and alone_ok:
            names = ", ".join(f"'{ctx.trace.name}'" for ctx, _ in failing)
            lines.append(f"each trace alone has a model {bounds}, but none explains {names} together")
            found = _smallest_contradicting_set(domain, traces, settings, deadline) if len(traces) > 2 else None
            if found is not None:
                singled = [t for t in traces if t.name in found]
                names = [f"'{name}'" for name in found]
                listed = f"{', '.join(names[:-1])} and {names[-1]}"
                every = "all " if len(found) == len(traces) else ""
                together = "both" if len(found) == 2 else f"them together, any {len(found) - 1} of them has one"
                lines.append(
                    f"the smallest set that contradicts itself: {every}traces {listed} (no model explains "
                    f"{together}; --drop-traces 1 sets one aside)"
                )
        for ctx, failure in failing[:3]:
            lines.append(f"in M~, trace '{ctx.trace.name}': {_describe(ctx, failure)}")
    reorderable = _reorderable(singled, settings)
    if reorderable:
        lines.append(
            "if a teacher did steps out of order: --reorder 1 judges a trace in an order of its steps M~ cannot "
            f"tell from it (such orders, one exchange away: {reorderable})"
        )
    if need:
        lines.append(f"to widen the search: --init-facts {need} (what M* needs), or {_widen(settings, init=False)}")
    else:
        lines.append(f"to widen the search: {_widen(settings)}")
    if allows_negative(domain.requirements) and not settings.negative_edits:
        lines.append("M~ declares :negative-preconditions: --negative-edits lets a model also require a new fact "
                     "false (a larger search)")  # fmt: skip
    return lines


def _dropped_lines(
    traces: list[Trace], settings: LearnSettings, dropped: dict[str, DroppedFacts]
) -> tuple[list[str], int]:
    """The traces whose plans need more dropped start facts than --init-facts allows (M* explains them
    only with those facts; another model may not need them), and the most one of them needs (0: none)."""
    lines = []
    need = 0
    for t in traces:
        d = dropped.get(t.name)
        if d is None or len(d.needed) <= settings.init_facts:
            continue
        first = d.needed[settings.init_facts]
        need = max(need, len(d.needed))
        lines.append(
            f"trace '{t.name}': M* explains it only with {len(d.needed)} start fact(s) of removed predicates that "
            f"projection dropped (step {first.step}, {first.action}, needs {first.fact}; the trace directory's "
            f"record), and --init-facts {settings.init_facts} lets a model assume {settings.init_facts} per trace"
        )
    return lines, need


def _smallest_contradicting_set(
    domain: Domain, traces: list[Trace], settings: LearnSettings, deadline: float
) -> tuple[str, ...] | None:
    """The names of a smallest set of traces that no model within the bounds explains together (the traces
    are known to contradict as a whole, each alone to have a model): the sets of two first, then of three,
    ...; the whole set when every smaller one has a model. None when the deadline came first, or a smaller
    set's search ran out of it (that set is not known to have a model)."""
    for size in range(2, len(traces)):
        unknown = False
        for subset in combinations(traces, size):
            left = deadline - time.monotonic()
            if left <= 0:
                return None
            explained = _explained_alone(domain, list(subset), settings, left)
            if explained is False:
                return tuple(t.name for t in subset)
            unknown |= explained is None
        if unknown:
            return None
    return tuple(t.name for t in traces)


def _reorderable(traces: list[Trace], settings: LearnSettings) -> str:
    """The traces that have an order of their steps M~ cannot tell from theirs, with how many ('' when none
    has, or a trace relaxation is set: they are one at a time)."""
    if any(getattr(settings, name) for name in TRACE_RELAXATIONS) or search_method(settings.method).online:
        return ""
    counts = [(t.name, len(reorderings(t, 1))) for t in traces]
    return ", ".join(f"trace '{name}' {n}" for name, n in counts if n)


def _explained_alone(domain: Domain, traces: list[Trace], settings: LearnSettings, seconds: float) -> bool | None:
    """Whether some model within the bounds explains `traces` without the others (None: the budget ran out first)."""
    # the same test (and relaxation of it), one search by SS within `seconds`
    alone = replace(settings, method="ss", time_limit=seconds, max_models=None, memory_limit=None, drop_traces=0,
                    recheck=False, pure_os=False)  # fmt: skip
    candidates, stats = search_models(domain, traces, alone)
    if candidates:
        return True
    return False if stats.complete else None


def _describe(ctx: TraceContext, failure: Failure) -> str:
    """M~'s failure on a trace, in the trace's steps."""
    steps = ctx.trace.plan.steps
    if failure.kind == FailureKind.SKIP:
        k = failure.step
        return f"step {k + 1}, {format_step(steps[k])}, is not applicable ({failure.test.name}, {failure.test.value})"
    k = failure.divergence
    if failure.test == Criterion.C2:
        return (
            f"step {k + 1}, {format_step(steps[k])}, is not needed to reach the goal (C2, well-justification): "
            "a model must make some later step need it"
        )
    cost = sum(ctx.action(ref).cost for ref in failure.plan)
    where = f"it leaves the trace at step {k + 1}"
    if k < len(failure.plan):
        op, args = failure.plan[k]
        where += f" with {format_step((ctx.space.domain.operators[op].name, args))}"
    if k < len(steps):
        where += f" instead of {format_step(steps[k])}"
    return (
        f"a plan of cost {cost} is cheaper than the trace's {ctx.cost} (C3, optimality); {where}: "
        "a model must rule it out"
    )


def _bounds(settings: LearnSettings) -> str:
    return (
        f"within the bounds (at most {settings.max_changes} edits, {settings.max_predicates} new predicate(s) "
        f"of arity <= {settings.max_arity}, {settings.init_facts} unknown start fact(s) per trace)"
    )


def _widen(settings: LearnSettings, init: bool = True) -> str:
    """The bounds one step wider: --max-changes, --max-arity (up to 4), --max-predicates, --init-facts."""
    options = [f"--max-changes {settings.max_changes + 2}"]
    if settings.max_arity < MAX_ARITY:
        options.append(f"--max-arity {settings.max_arity + 1}")
    options.append(f"--max-predicates {settings.max_predicates + 1}")
    if init:
        options.append(f"--init-facts {settings.init_facts + 1}")
    return ", ".join(options[:-1]) + f" or {options[-1]}"
