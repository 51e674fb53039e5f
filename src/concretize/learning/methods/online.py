"""OS, online search (paper III.G): SS one trace at a time, each iteration seeded with the previous
candidates; when they cannot be extended to explain the new trace within the bounds, that iteration
starts again from M~ with every trace so far (our extension; `pure_os` is the paper's OS, which ends
empty there)."""

from __future__ import annotations

from dataclasses import asdict

from concretize.learning.methods.base import SearchMethod
from concretize.learning.methods.context import SearchContext
from concretize.learning.methods.sample_based import uniform_cost
from concretize.learning.modelspace import ModelKey
from concretize.learning.settings import LearnSettings
from concretize.learning.stats import Iteration, LearnStats


def online(ctx: SearchContext) -> list[ModelKey]:
    """OS: SS on trace k (with --recheck: then traces 1..k-1), seeded with iteration k-1's candidates;
    on a dead end (no candidate within the bounds) SS from M~ on traces 1..k, unless `pure_os`."""
    n = len(ctx.traces)
    keys: list[ModelKey] = [()]
    for k in range(n):
        order = (k, *range(k)) if ctx.settings.recheck else (k,)
        before = ctx.models_searched
        extra = {"trace": k + 1, "traces": n}
        seeds, keys = keys, uniform_cost(ctx, keys, order, extra)
        restarted = not keys and not ctx.settings.pure_os and seeds != [()]
        if restarted:  # docs/search.md, "Online search that does not end empty"
            keys = uniform_cost(ctx, [()], (k, *range(k)), {**extra, "restart": True})
        ctx.stats.iterations.append(Iteration(ctx.traces[k].name, len(keys), ctx.models_searched - before, restarted))
        if not keys:
            break
    return keys


def _stats(stats: LearnStats, settings: LearnSettings) -> dict:
    return {
        "iterations": [asdict(it) for it in stats.iterations],
        "recheck": settings.recheck,
        "pure_os": settings.pure_os,
        "os_restarts": stats.os_restarts,
        "fail_earlier_trace": stats.fail_earlier_trace,
    }


METHOD = SearchMethod(name="os", display="OS", search=online, online=True, stats=_stats)
