"""Per-call time of the bounded optimal planners: the builtin A* against the Fast Downward backend.

A bounded call answers "is there a plan cheaper than B?", the optimality test C3 of
the model search. For every problem both planners are timed in the same run, on
B = optimum (no plan: the search must prove it) and B = optimum + 1 (a plan exists),
and the median time per call is printed with the ratio FD / builtin.

Two problem sets: the IPC problems of tests/test_planner.py, and trace-sized ones
(IPC problems with a 4-10 step optimum and at most 100 ground actions, plus the
packing paper example), the size of the tasks a model search tests thousands of
times. The builtin planner gets the ground task's search masks ready-made, as the
model search hands them over; Fast Downward gets the PDDL (written, translated and
searched at each call). Every answer is checked (no plan for B = optimum, a plan
cheaper than B otherwise).

Run from the repository root, in the project's virtualenv:

    python benchmarks/planner.py

Options: `--set ipc` or `--set tiny` for one set, `--bounded-heuristic hmax` to
time another heuristic in the builtin bounded mode, `--fd-runs N` and
`--min-seconds S` for the repetitions.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass

from concretize.data import data_path
from concretize.planning.backends import BuiltinPlanner, FastDownwardPlanner, Instance, PlanResult
from concretize.strips.pddl_io import parse_domain, parse_problem

IPC = data_path("ipc")  # the IPC corpus
# The domains of tests/test_planner.py.
TEST_DOMAINS = (
    "blocksworld",
    "childsnack",
    "elevators",
    "ferry",
    "gold-miner",
    "rovers",
    "spanner",
    "tpp",
    "transport",
    "visitall",
)
TINY_STEPS = range(4, 11)
TINY_ACTIONS = 100


@dataclass
class Case:
    name: str
    instance: Instance
    optimum: int


def ipc_cases(index: dict) -> list[Case]:
    cases = []
    for dom in TEST_DOMAINS:
        domain = parse_domain(IPC / dom / "domain.pddl")
        for p in index[dom]["problems"]:
            inst = Instance(domain, parse_problem(IPC / dom / p["file"], domain))
            cases.append(Case(f"{dom}/{p['file'].removesuffix('.pddl')}", inst, p["optimal_cost"]))
    return cases


def tiny_cases(index: dict) -> list[Case]:
    cases = []
    for dom, entry in sorted(index.items()):
        small = [
            p for p in entry["problems"] if p["optimal_length"] in TINY_STEPS and p["ground_actions"] <= TINY_ACTIONS
        ]
        if not small:
            continue
        try:
            domain = parse_domain(IPC / dom / "domain.pddl")
        except Exception as exc:  # a domain our reader rejects is left out, and said so
            print(f"(skipping {dom}: {str(exc).splitlines()[0][:80]})", file=sys.stderr)
            continue
        for p in small:
            inst = Instance(domain, parse_problem(IPC / dom / p["file"], domain))
            cases.append(Case(f"{dom}/{p['file'].removesuffix('.pddl')}", inst, p["optimal_cost"]))
    domain = parse_domain(data_path("packing", "domain.pddl"))
    inst = Instance(domain, parse_problem(data_path("packing", "paper.pddl"), domain))
    optimum = BuiltinPlanner().solve(inst).answer()
    assert optimum is not None
    cases.append(Case("packing/paper", inst, optimum.cost))
    return cases


def timed(call: Callable[[], PlanResult | None], runs: int, min_seconds: float) -> tuple[float, PlanResult | None]:
    """Median seconds per call over at least `runs` calls (more while under `min_seconds`)."""
    times: list[float] = []
    result = None
    start = time.perf_counter()
    while len(times) < runs or (time.perf_counter() - start < min_seconds and len(times) < 1000):
        t = time.perf_counter()
        result = call()
        times.append(time.perf_counter() - t)
    return statistics.median(times), result


def check(case: Case, bound: int, result: PlanResult | None, who: str) -> None:
    if bound == case.optimum:
        assert result is None, f"{who} found a plan cheaper than the optimum on {case.name}"
    else:
        assert result is not None and result.cost < bound, f"{who} found no plan cheaper than {bound} on {case.name}"


def run_set(title: str, cases: list[Case], builtin: BuiltinPlanner, fd: FastDownwardPlanner, args) -> None:
    print(f"\n{title}: median ms per bounded call (ratio = FD / builtin)")
    header = f"{'problem':<24}{'opt':>4}{'acts':>6} | {'B=opt':^28} | {'B=opt+1':^28}"
    sub = f"{'':<34} | {'builtin':>9}{'FD':>9}{'ratio':>9}  | {'builtin':>9}{'FD':>9}{'ratio':>9}"
    print(header)
    print(sub)
    print("-" * len(sub))
    med: dict[tuple[str, int], list[float]] = {}
    for case in cases:
        inst = case.instance
        n_actions = len(inst.search.pre)  # the masks are ready before timing, as in the model search
        row = f"{case.name:<24}{case.optimum:>4}{n_actions:>6} |"
        for k, bound in enumerate((case.optimum, case.optimum + 1)):
            tb, rb = timed(lambda i=inst, b=bound: builtin.solve(i, b).answer(), 3, args.min_seconds)
            check(case, bound, rb, "builtin")
            tf, rf = timed(lambda i=inst, b=bound: fd.solve(i, b).answer(), args.fd_runs, 0.0)
            check(case, bound, rf, "FD")
            med.setdefault(("builtin", k), []).append(tb)
            med.setdefault(("fd", k), []).append(tf)
            med.setdefault(("ratio", k), []).append(tf / tb)
            row += f" {tb * 1e3:>9.3f}{tf * 1e3:>9.2f}{tf / tb:>9.1f} |"
        print(row, flush=True)
    print("-" * len(sub))
    summary = f"{'median over ' + str(len(cases)) + ' problems':<34} |"
    for k in (0, 1):
        b, f = statistics.median(med[("builtin", k)]), statistics.median(med[("fd", k)])
        summary += f" {b * 1e3:>9.3f}{f * 1e3:>9.2f}{f / b:>9.1f} |"
    print(summary)
    for k, label in ((0, "B=opt  "), (1, "B=opt+1")):
        ratios = med[("ratio", k)]
        print(
            f"{label}: FD/builtin per problem: median {statistics.median(ratios):.1f}x, "
            f"min {min(ratios):.1f}x, max {max(ratios):.1f}x"
        )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--set", choices=("all", "ipc", "tiny"), default="all")
    parser.add_argument("--bounded-heuristic", default=BuiltinPlanner().bounded_heuristic)
    parser.add_argument("--fd-runs", type=int, default=3, help="FD calls per measurement (default 3)")
    parser.add_argument("--min-seconds", type=float, default=0.3, help="builtin: repeat for at least this long")
    args = parser.parse_args(argv)
    index = json.loads((IPC / "index.json").read_text())
    builtin = BuiltinPlanner(bounded_heuristic=args.bounded_heuristic)
    fd = FastDownwardPlanner()
    print(f"builtin bounded heuristic: {args.bounded_heuristic}; FD: astar(lmcut(), bound=B)")
    try:
        if args.set in ("all", "tiny"):
            run_set("Trace-sized problems", tiny_cases(index), builtin, fd, args)
        if args.set in ("all", "ipc"):
            run_set("IPC problems of tests/test_planner.py", ipc_cases(index), builtin, fd, args)
    finally:
        fd.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
