"""BF, brute force (paper III.E): every canonical model by cost, each judged once; the passing ones of the
first cost that has any."""

from __future__ import annotations

from concretize.learning.counting import level_sizes
from concretize.learning.enumeration import ModelEnumerator, parent
from concretize.learning.methods.base import SearchMethod
from concretize.learning.methods.context import SearchContext
from concretize.learning.modelspace import ModelKey
from concretize.learning.modeltest import TraceOutcome
from concretize.learning.repairs import RepairGenerator, disjoint_count
from concretize.learning.settings import LearnSettings
from concretize.learning.stats import LearnStats
from concretize.planning.outcome import BudgetStop


def brute_force(ctx: SearchContext) -> list[ModelKey]:
    """BF: every canonical model by cost, each judged once; the passing ones of the first cost
    that has any.

    A level of cost c is judged by a walk down the tree of `enumeration.py` to depth c,
    testing the models on the way for their failures. Every model containing a failing
    model Q passes only if the edits it adds to Q repair each trace Q fails, and those
    lie on known (operator, list) pairs (docs/search.md, "Brute force by refutation"):
    a subtree whose every model misses some of them within the edits left is refuted
    whole, without being walked, and at depth c only the children of Q that repair every
    trace it fails (`RepairGenerator.final_repairs`) go through the model test. The
    level's size is counted (`counting.py`), not listed, and nothing grows with it: the
    walk holds its path.
    """
    s = ctx.settings
    ctx.found = []
    ctx.enumerated += 1
    root = ctx.test_once(())
    if ctx.passes(root, ctx.traces):
        return [()]
    enum = ModelEnumerator(ctx.space, s.max_arity, s.max_predicates)
    # No model has more edits than its predicates can hold: levels past that are empty (not counted, not walked).
    top = min(s.max_changes, s.max_predicates * sum(len(u) for u in enum.universe))
    every = level_sizes(enum, top, ctx.check_resources)  # the counts depend on sigma only through n
    ctx.stats.model_space = sum(sum(counts) for counts in every)
    for sigma in range(1, s.max_predicates + 1):
        ctx.check_resources()
        enum = ModelEnumerator(ctx.space, s.max_arity, sigma)
        gen = RepairGenerator(ctx.space, s.max_arity, sigma, s.max_changes)
        sizes = every[: sigma + 1]
        for cost in range(1, top + 1):
            ctx.current_cost = cost
            # an earlier phase judged every model with fewer predicates
            size = sum(sizes[n][cost] for n in range(sigma + 1)) if sigma == 1 else sizes[sigma][cost]
            if s.max_models is not None and ctx.models_searched + size > s.max_models:
                raise BudgetStop(
                    f"model budget of {s.max_models} reached: BF judges whole cost levels, "
                    f"and the next one has {size} models"
                )
            _judge(ctx, enum, gen, (), root, (), cost, sigma)
            ctx.enumerated += size
            if ctx.found:
                return list(ctx.found)
    return []


def _judge(
    ctx: SearchContext,
    enum: ModelEnumerator,
    gen: RepairGenerator,
    key: ModelKey,
    outcomes: list[TraceOutcome],
    open_: tuple[int, ...],
    left: int,
    sigma: int,
) -> None:
    """Judge the descendants of the failing model `key` with `left` edits more and, in phase
    `sigma` > 1, exactly `sigma` predicates; the passing ones go to `ctx.found`.

    `open_`: the repairs the ancestors still need, each a mask of (operator, list) pairs
    one of the edits added from here on must lie on.
    """
    ctx.check_budget()
    ctx.report({"sigma": sigma, "tested": ctx.tester.tests})
    model = ctx.model(key)
    with ctx.stats.timing("successors"):
        needs = (*open_, *(gen.repair_lists(model, o, ctx.tester) for o in outcomes))
        if not _hittable(needs, left):
            return
        exact = None if sigma == 1 else sigma
        if left == 1:
            final = gen.final_repairs(model, outcomes, ctx.tester)
            live = {c for c in final if parent(c) == key and (exact is None or len(c) == exact)}
            if not live:
                return
            chosen = [c for c, pair in enum.extensions(key, exact) if c in live and _hits_all(needs, pair)]
    if left == 1:
        for child in chosen:
            ctx.check_time()
            if ctx.passes(ctx.test_once(child), ctx.traces):
                ctx.found.append(child)
        return
    for child, pair in enum.extensions(key):
        if len(child) + left - 1 < sigma:
            continue  # each edit adds at most one predicate
        rest = tuple(n for n in needs if not n & pair)
        if not _hittable(rest, left - 1):
            continue
        _judge(ctx, enum, gen, child, ctx.test_once(child), rest, left - 1, sigma)


def _hits_all(needs: tuple[int, ...], pair: int) -> bool:
    return all(n & pair for n in needs)


def _hittable(needs: tuple[int, ...], edits: int) -> bool:
    """Whether `edits` edits can lie on a pair of every mask in `needs`: exactly up to two edits,
    by the pairwise disjoint masks (each needs an edit of its own) beyond."""
    if not needs:
        return True
    if edits == 0 or 0 in needs:
        return False
    if edits <= 2:
        smallest = min(needs, key=int.bit_count)
        rest = smallest
        while rest:
            bit = rest & -rest
            rest ^= bit
            if _hittable(tuple(n for n in needs if not n & bit), edits - 1):
                return True
        return False
    return disjoint_count(needs) <= edits


def _stats(stats: LearnStats, settings: LearnSettings) -> dict:
    return {"model_space": stats.model_space}


METHOD = SearchMethod(name="bf", display="BF", search=brute_force, stats=_stats)
