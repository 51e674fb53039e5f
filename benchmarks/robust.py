"""Exact robust planning: time and success probability against the number of worlds.

For each benchmark the candidate models are learned once (SS, --init-facts 1) from
teacher traces with one predicate removed; the worlds are the paper's compilation
(every candidate with every subset of the new atoms some action requires, equally
likely). For n = 1, 2, 4, ... 64 the benchmark draws n distinct worlds (weighted by
their probability, without replacement; probabilities renormalised over the n) and
runs the exact robust search on them, printing the time, the expansions, the success
probability and cost of the robust plan, and the default plan's (optimal in M~)
probability over the same worlds. A search stopped by the time limit prints `+` after
its expansions and `<=U` with its proven upper bound.

Run from the repository root, in the project's virtualenv:

    python benchmarks/robust.py --time-limit 60

or name benchmarks: `python benchmarks/robust.py packing-4x3`.
"""

from __future__ import annotations

import argparse
import random
import sys
from dataclasses import dataclass, replace
from pathlib import Path

from concretize.api import learn
from concretize.data import data_path
from concretize.learning.candidates import CandidateSet
from concretize.learning.settings import LearnSettings
from concretize.planning.backends import BuiltinPlanner
from concretize.robust.planner import default_plan, plan_over_worlds
from concretize.robust.worlds import WorldSet, build_worlds
from concretize.strips.model import Domain, Problem
from concretize.strips.pddl_io import parse_domain, parse_problem, parse_problem_text
from concretize.traces.projection import project_problem
from concretize.traces.teacher import teacher_traces

IPC = data_path("ipc")  # the IPC corpus
PACKING_4X3 = """
(define (problem packing-4x3) (:domain packing)
  (:objects vase glass book cup - item box1 box2 box3 - box)
  (:init (handempty) (on_shelf vase) (on_shelf glass) (on_shelf book) (on_shelf cup)
         (box_empty box1) (box_empty box2) (box_empty box3) (not_fragile book) (not_fragile cup))
  (:goal (and (item_packed vase) (item_packed glass) (item_packed book) (item_packed cup))))
"""


@dataclass(frozen=True)
class Benchmark:
    """A domain with removed predicates, teaching problems and the problem to plan for."""

    name: str
    domain: Path
    removed: frozenset[str]
    teaching: tuple[Path, ...]
    test: Path | str  # a file, or the problem's PDDL text

    def load(self) -> tuple[Domain, CandidateSet, Problem]:
        complete = parse_domain(self.domain)
        problems = [(p.stem, parse_problem(p, complete)) for p in self.teaching]
        incomplete, traces = teacher_traces(complete, self.removed, problems, BuiltinPlanner())
        result = learn(incomplete, traces, LearnSettings(init_facts=1))
        if isinstance(self.test, Path):
            test = parse_problem(self.test, complete)
        else:
            test = parse_problem_text(self.test, complete)
        return complete, result, project_problem(test, self.removed)


def _packing(name: str, test: Path | str) -> Benchmark:
    teaching = tuple(data_path("packing", f"{n}.pddl") for n in ("paper", "train2"))
    return Benchmark(name, data_path("packing", "domain.pddl"), frozenset({"not_fragile"}), teaching, test)


BENCHMARKS = {
    "rovers": Benchmark(
        "rovers",
        IPC / "rovers" / "domain.pddl",
        frozenset({"calibrated"}),
        tuple(IPC / "rovers" / f"p0{i}.pddl" for i in (1, 2, 3)),
        IPC / "rovers" / "p04.pddl",
    ),
    "packing-demo": _packing("packing-demo", data_path("packing", "demo.pddl")),
    "packing-4x3": _packing("packing-4x3", PACKING_4X3),
}


def subset(ws: WorldSet, n: int, rng: random.Random) -> WorldSet | None:
    """n distinct worlds drawn by probability without replacement, renormalised; None if there are fewer."""
    if n > len(ws.worlds):
        return None
    pool = list(ws.worlds)
    chosen = []
    for _ in range(n):
        pick = rng.choices(range(len(pool)), weights=[float(w.probability) for w in pool])[0]
        chosen.append(pool.pop(pick))
    total = sum(w.probability for w in chosen)
    return replace(ws, worlds=[replace(w, probability=w.probability / total) for w in chosen])


def run(bench: Benchmark, sizes: list[int], time_limit: float, seed: int) -> None:
    _, cs, problem = bench.load()
    ws = build_worlds(cs, problem, "powerset", max_worlds=100_000)
    print(f"{bench.name}: {len(cs.candidates)} candidates, {len(ws.worlds)} powerset worlds", flush=True)
    planner = BuiltinPlanner()
    rng = random.Random(seed)
    for n in sizes:
        sub = subset(ws, n, rng)
        if sub is None:
            break
        result = plan_over_worlds(sub, time_limit=time_limit)
        default = default_plan(sub, planner)
        expanded = f"{result.expanded}{'' if result.complete else '+'}"
        probability = f"{result.probability:.3f}" + ("" if result.complete else f" <={result.upper_bound:.3f}")
        row = (
            bench.name,
            str(n),
            f"{result.seconds:.2f}",
            expanded,
            probability,
            str(result.cost),
            f"{default.probability:.3f}" if default else "-",
        )
        print("  ".join(f"{c:>{w}}" for c, w in zip(row, WIDTHS, strict=True)), flush=True)


HEADER = ("benchmark", "worlds", "time s", "expanded", "P(robust)", "cost", "P(default)")
WIDTHS = (13, 6, 8, 9, 14, 4, 10)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("benchmarks", nargs="*", default=list(BENCHMARKS), help=f"any of {', '.join(BENCHMARKS)}")
    parser.add_argument("--time-limit", type=float, default=60.0, help="per robust search (default 60 s)")
    parser.add_argument("--max-worlds", type=int, default=64, help="largest number of worlds (default 64)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    sizes = [2**k for k in range(args.max_worlds.bit_length()) if 2**k <= args.max_worlds]
    print("  ".join(f"{h:>{w}}" for h, w in zip(HEADER, WIDTHS, strict=True)))
    for name in args.benchmarks:
        run(BENCHMARKS[name], sizes, args.time_limit, args.seed)
    return 0


if __name__ == "__main__":
    sys.exit(main())
