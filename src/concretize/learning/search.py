"""Model-space search for candidate models: the methods of the registry (`methods/`: brute force, BF, paper
III.E; sample-based, SS, III.F; online, OS, III.G) over the excused-step tiers, and the weighted candidates.

All three search canonical models by cost (number of edits), for sigma = 1, 2, ...
new predicates up to `max_predicates`, each phase bounded by `max_changes`. When the
first passing model of cost c appears, every model of cost c (BF) or every queued one
(SS, OS) is judged and the passing ones are the candidates. BF judges every canonical
model, testing those its walk (enumeration.py) cannot refute by their ancestors'
failures and counting the rest (counting.py); SS is a uniform-cost search that expands a failing
model only by the repairs of a failure (repairs.py); OS runs SS one trace at a time,
seeding each iteration with the previous candidates, and when they cannot be extended
to explain the new trace within the bounds it restarts that iteration from M~ with
every trace so far (our extension; `pure_os` is the paper's OS, which ends empty there).
"""

from __future__ import annotations

import time
from dataclasses import replace

from concretize.errors import InputError
from concretize.learning.candidates import Candidate
from concretize.learning.methods import search_method
from concretize.learning.methods.context import Progress, SearchContext
from concretize.learning.settings import LearnSettings
from concretize.learning.stats import LearnStats
from concretize.strips.model import Domain
from concretize.traces.teacher import Trace

__all__ = ["Progress", "search_models"]


def search_models(
    domain: Domain,
    traces: list[Trace],
    settings: LearnSettings,
    progress: Progress | None = None,
    must_excuse: frozenset[str] = frozenset(),
    detours: dict[str, tuple[int, ...]] | None = None,
) -> tuple[list[Candidate], LearnStats]:
    """The weighted candidates of `domain` (M~) that explain `traces` (C1, C2, C3 on every trace), and the stats.

    With `settings.unjustified`, the fewest excused steps over all traces first: one search per
    total, from one per trace of `must_excuse` (traces no model within the bounds explains whole,
    noise.py) up, until one has candidates; with `settings.as_reached`, the same over the traces judged by the
    state they reached, from one. With `settings.cut_detours`, the same over the cuts of
    `detours` (trace -> the steps of its detour finding), from the smallest total that cuts one. With
    `settings.reorder`, one search at that total of exchanges (docs/search.md: the fewest edits, not the
    fewest exchanges, first).
    """
    settings.check()
    if not traces:
        raise InputError("learning needs at least one trace")
    stats = LearnStats(method=settings.method, planner=settings.planner, traces=len(traces))
    start = time.perf_counter()
    least = [int(t.name in must_excuse) for t in traces]
    totals: list[int | None] | range = [None]
    cuts = None
    if settings.unjustified:
        totals = range(sum(least), settings.unjustified * len(traces) + 1)
    elif settings.reorder:  # one search: the fewest edits over every model that passes with <= N exchanges
        totals = [settings.reorder]
    elif settings.as_reached:  # judged by the end is weaker than whole: total 0's models pass at 1 too
        totals = range(max(sum(least), 1), min(settings.as_reached, len(traces)) + 1)
    elif settings.cut_detours and detours:
        cuts = {i: detours[t.name] for i, t in enumerate(traces) if t.name in detours}
        least = [len(cuts[i]) if least[i] and i in cuts else least[i] for i in range(len(traces))]
        totals = _cut_totals(cuts, least)
    searched = generated = 0
    for excuses in totals:
        tier = settings
        if settings.time_limit is not None:
            left = settings.time_limit - (time.perf_counter() - start)
            tier = replace(settings, time_limit=max(left, 1e-3))
        search = SearchContext(domain, traces, tier, stats, progress, excuses, least, cuts)
        keys = search.run()
        if excuses is not None:
            stats.excused_tiers.append({"excused": excuses, "models_searched": search.models_searched})
        if keys or not stats.complete or excuses == totals[-1]:
            break
        searched += search.models_searched
        generated += len(search.generated) + search.enumerated
    with stats.timing("weights"):
        candidates = search.weigh(keys)
    search.finish()
    stats.models_searched += searched
    stats.models_generated += generated
    stats.seconds = time.perf_counter() - start
    if search_method(settings.method).online:
        stats.fail_earlier_trace = sum(1 for c in candidates if c.failed_traces)
    return candidates, stats


def _cut_totals(cuts: dict[int, tuple[int, ...]], least: list[int]) -> list[int]:
    """The totals of cut steps to search, smallest first: every sum of some traces' cuts (those `least` needs
    always among them) that cuts at least one step."""
    sums = {sum(least)}
    for i, cut in cuts.items():
        if not least[i]:
            sums |= {x + len(cut) for x in sums}
    return sorted(x for x in sums if x > 0)
