"""`concretize suggest` on a pool of 50 problems and 10 candidates, against a reference in the same run.

The candidates are those of Rovers without `have_image` after the configuration's first
trace (rovers-img: 11 candidates; the first 10 are kept, weights renormalised), the pool
50 problems of the seeded Rovers generator projected onto M~. The reference is the least
any such score needs: one optimal plan per teacher world and problem (worlds built, an A*
each), timed on the same pool right before. A second, smaller run takes the packing
domain without `not_fragile` learned with one unknown start fact (5 candidates, 20-60
teacher worlds per problem), where completions multiply the worlds.

Run from the repository root, in the project's virtualenv:

    python benchmarks/suggest.py            # or: --pool 50 --candidates 10 --packing 10
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

from concretize.api import learn
from concretize.data import data_path
from concretize.evaluation.configs import configuration, instances
from concretize.evaluation.teaching import generated_pool
from concretize.learning.candidates import CandidateSet
from concretize.learning.settings import LearnSettings
from concretize.planning.astar import astar
from concretize.planning.backends import BuiltinPlanner
from concretize.robust.worlds import build_worlds
from concretize.strips.pddl_io import parse_domain, parse_problem
from concretize.teaching.suggest import DEFAULT_MAX_WORLDS, DEFAULT_SAMPLES, suggest, world_problems
from concretize.traces.teacher import teacher_traces


def rovers(candidates: int, pool: int) -> tuple[str, CandidateSet, list]:
    config = configuration("rovers-img")
    planner = BuiltinPlanner()
    incomplete, traces = teacher_traces(
        config.complete, frozenset(config.removed), instances(config, planner).traces[:1], planner
    )
    cs = learn(incomplete, traces, config.settings("ss"))
    kept = cs.candidates[:candidates]
    total = sum(c.support for c in kept)
    cs = replace(cs, candidates=[replace(c, weight=c.support / total) for c in kept])
    problems = [(name, projected) for name, _, projected in generated_pool("rovers", incomplete, pool, "bench")]
    return f"rovers-img, first trace, {len(kept)} of {len(kept) + 1} candidates", cs, problems


def packing(pool: int) -> tuple[str, CandidateSet, list]:
    complete = parse_domain(data_path("packing", "domain.pddl"))
    removed = frozenset({"not_fragile"})
    named = [(n, parse_problem(data_path("packing", f"{n}.pddl"), complete)) for n in ("paper", "train2")]
    incomplete, traces = teacher_traces(complete, removed, named, BuiltinPlanner())
    cs = learn(incomplete, traces, LearnSettings(method="ss", init_facts=1))
    problems = [(name, projected) for name, _, projected in generated_pool("packing", incomplete, pool, "bench")]
    return f"packing without not_fragile, --init-facts 1, {len(cs.candidates)} candidates", cs, problems


def reference(cs: CandidateSet, problems: list) -> tuple[float, int]:
    """Seconds for one optimal plan per teacher world and problem, and the number of worlds."""
    start = time.perf_counter()
    worlds = 0
    for _, problem in problems:
        ws = build_worlds(cs, problem, "learned", DEFAULT_MAX_WORLDS, DEFAULT_SAMPLES, 0)
        worlds += len(ws.worlds)
        for sp in world_problems(ws):
            astar(sp)
    return time.perf_counter() - start, worlds


def measure(title: str, cs: CandidateSet, problems: list) -> None:
    ref, worlds = reference(cs, problems)
    start = time.perf_counter()
    ranking = suggest(cs, problems)
    took = time.perf_counter() - start
    per = [r.worlds for r in ranking.ranked]
    verdicts = [r.verdict for r in ranking.ranked]
    print(title)
    print(f"  problems           {len(problems)} ({min(per)}-{max(per)} teacher worlds each, {worlds} in all)")
    print(f"  suggest            {took:8.2f} s  ({took / len(problems):.2f} s per problem)")
    print(f"  reference          {ref:8.2f} s  (one optimal plan per teacher world)")
    print(f"  ratio              {took / ref:8.1f}")
    print(
        f"  verdicts           {verdicts.count('splits')} split, {verdicts.count('splits on ties')} split on ties, "
        f"{verdicts.count('useless')} useless; exact: {all(r.exact for r in ranking.ranked)}"
    )
    top = ranking.top
    print(f"  top                {top.name}: score {float(top.score):.3f}, {top.why()}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pool", type=int, default=50, help="Rovers problems (50)")
    parser.add_argument("--candidates", type=int, default=10, help="Rovers candidates kept (10)")
    parser.add_argument("--packing", type=int, default=10, help="packing problems (10; 0 skips the run)")
    args = parser.parse_args()
    measure(*rovers(args.candidates, args.pool))
    if args.packing:
        measure(*packing(args.packing))


if __name__ == "__main__":
    main()
