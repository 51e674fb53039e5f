"""SS, sample-based search (paper III.F): a uniform-cost search that expands a failing model only by the
repairs of a failure (repairs.py)."""

from __future__ import annotations

from concretize.learning.methods.base import SearchMethod
from concretize.learning.methods.context import SearchContext
from concretize.learning.modelspace import ModelKey
from concretize.learning.repairs import RepairGenerator


def uniform_cost(ctx: SearchContext, seeds: list[ModelKey], order: tuple[int, ...], extra: dict) -> list[ModelKey]:
    """SS: uniform-cost search from `seeds` by repairs; the passing models of the first passing cost.

    One cost level at a time, and within a level first the models that can pass (a
    successor that repairs every trace its parent fails, `RepairGenerator.expand`):
    the others cannot, so they are tested only if no model of the level passes, for the
    failures that expand them (docs/search.md, "Which failure SS repairs").
    """
    s = ctx.settings
    start_sigma = max([1, *(len(k) for k in seeds)])
    for sigma in range(start_sigma, s.max_predicates + 1):
        gen = RepairGenerator(ctx.space, s.max_arity, sigma, s.max_changes)
        levels: dict[int, dict[ModelKey, bool]] = {}  # cost -> model -> whether it can pass
        for k in seeds:
            _add(levels, k, ctx.model(k).cost, True)
        ctx.generated.update(seeds)
        ctx.found = []
        while levels:
            cost = min(levels)
            level = levels.pop(cost)
            ctx.current_cost = cost
            hopeful = [k for k, h in level.items() if h]
            failing = []
            for i, key in enumerate([*hopeful, *(k for k, h in level.items() if not h)]):
                if i == len(hopeful) and (ctx.found or cost == s.max_changes):
                    break  # the rest cannot pass and will not be expanded
                ctx.queue_size = sum(map(len, levels.values())) + len(level) - i - 1
                ctx.report({**extra, "sigma": sigma})
                outcomes = ctx.test(key, order)
                if ctx.passes(outcomes, order):
                    ctx.found.append(key)
                else:
                    failing.append((key, outcomes))
            if ctx.found:
                return list(ctx.found)
            with ctx.stats.timing("successors"):  # a budget stop inside still counts its time
                for j, (key, outcomes) in enumerate(failing):
                    if j % 64 == 0:
                        ctx.check_budget()
                    can_pass, others = gen.expand(ctx.model(key), outcomes, ctx.tester)
                    for k in sorted(can_pass):
                        _add(levels, k, cost + 1, True)
                    for k in sorted(others):
                        _add(levels, k, cost + 1, False)
                    ctx.generated.update(can_pass, others)
    return []


def _add(levels: dict[int, dict[ModelKey, bool]], key: ModelKey, cost: int, hopeful: bool) -> None:
    """Queue `key` at `cost`; a model queued as one that can pass stays one."""
    level = levels.setdefault(cost, {})
    if not level.get(key, False):
        level[key] = hopeful


def sample_based(ctx: SearchContext) -> list[ModelKey]:
    """SS: one uniform-cost search from M~ on every trace."""
    return uniform_cost(ctx, [()], tuple(range(len(ctx.traces))), {})


METHOD = SearchMethod(name="ss", display="SS", search=sample_based)
