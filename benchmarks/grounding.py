"""Grounding and validation against input size: a chain of rooms, duplicate start facts, many objects.

Three generated inputs, each at growing sizes, each timed against a reference measured in
the same run:

- `chain N`: a domain whose one action binds two rooms, `(move ?from ?to)` with
  `(connected ?from ?to)` and `(at ?from)`, on a chain of N rooms (the robot at one end, the
  goal at the other). Timed: `planning.grounding.ground` (the relaxed-reachability fixpoint
  reaches one more room per layer, so a join redone over every reached fact at every layer is
  cubic in N); the reference is Fast Downward's translator (`fast-downward-translate`, its
  parse, normalisation and grounding to SAS+) on the same files, when the wheel is installed.
- `dups N`: the chain of 50 rooms with N duplicates of one start fact; timed: parsing the
  problem (`parse_problem`, which validates it) and grounding it, as `concretize check` does.
- `objects N`: a problem of N objects (rooms of a chain of N); timed: `parse_problem`
  (validation in strips/validation.py) and the grounding.

It prints, per input and size, the seconds of each phase, the ratio to the reference and the
growth from the previous size (about 2 for linear work when the size doubles). Run from the
repository root, in the project's virtualenv:

    python benchmarks/grounding.py [--sizes 100,200,300,500,1000]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from concretize.planning.grounding import ground
from concretize.strips.pddl_io import parse_domain_text, parse_problem_text

CHAIN_DOMAIN = """(define (domain chain)
  (:requirements :strips :typing)
  (:types room)
  (:predicates (at ?r - room) (connected ?a ?b - room) (visited ?r - room))
  (:action move
    :parameters (?from ?to - room)
    :precondition (and (at ?from) (connected ?from ?to))
    :effect (and (at ?to) (visited ?to) (not (at ?from)))))
"""


def chain_problem(n: int, duplicates: int = 0) -> str:
    """The chain of `n` rooms r0 .. r(n-1), connected both ways; at r0 (repeated `duplicates` times), goal r(n-1)."""
    rooms = " ".join(f"r{i}" for i in range(n))
    links = " ".join(f"(connected r{i} r{i + 1}) (connected r{i + 1} r{i})" for i in range(n - 1))
    starts = " ".join(["(at r0)"] * (1 + duplicates))
    return (
        f"(define (problem chain-{n}) (:domain chain)\n  (:objects {rooms} - room)\n"
        f"  (:init {starts} {links})\n  (:goal (visited r{n - 1})))\n"
    )


def seconds(work) -> tuple[float, object]:
    start = time.perf_counter()
    result = work()
    return time.perf_counter() - start, result


def fd_translate_seconds(domain_text: str, problem_text: str) -> float | None:
    """Fast Downward's translator on the same task, or None when the wheel is missing."""
    try:
        from concretize.planning.fd import translate
    except ImportError:
        return None
    with tempfile.TemporaryDirectory() as tmp:
        d, p = Path(tmp, "domain.pddl"), Path(tmp, "problem.pddl")
        d.write_text(domain_text)
        p.write_text(problem_text)
        try:
            return seconds(lambda: translate(d, p, Path(tmp, "output.sas")))[0]
        except (ImportError, ModuleNotFoundError):
            return None


def ratio(a: float, b: float | None) -> str:
    return f"{a / b:6.2f}" if b else "     -"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--sizes", default="100,200,300,500,1000", help="comma-separated chain lengths")
    parser.add_argument("--duplicates", default="50000,100000,200000", help="comma-separated duplicate counts")
    parser.add_argument("--objects", default="2500,5000,10000", help="comma-separated object counts")
    args = parser.parse_args()
    domain = parse_domain_text(CHAIN_DOMAIN, "chain.pddl")

    print("chain N: ground (s), FD translate (s), ground/FD, growth over the previous size")
    previous = None
    for n in (int(x) for x in args.sizes.split(",")):
        text = chain_problem(n)
        problem = parse_problem_text(text, domain, "chain.pddl")
        t, task = seconds(lambda problem=problem: ground(domain, problem))
        ref = fd_translate_seconds(CHAIN_DOMAIN, text)
        growth = ratio(t, previous)
        print(f"  {n:6d} rooms: {t:8.3f}  {ref if ref is None else round(ref, 3)!s:>8}  {ratio(t, ref)}  {growth}"
              f"   ({len(task.actions)} actions)")
        previous = t

    for label, sizes, make in (
        ("dups N (50 rooms, N duplicate start facts)", args.duplicates, lambda k: chain_problem(50, k)),
        ("objects N (a chain of N rooms)", args.objects, chain_problem),
    ):
        print(f"{label}: parse+validate (s), ground (s), growth of the sum")
        previous = None
        for k in (int(x) for x in sizes.split(",")):
            text = make(k)
            tp, problem = seconds(lambda text=text: parse_problem_text(text, domain, "p.pddl"))
            tg, _ = seconds(lambda problem=problem: ground(domain, problem))
            print(f"  {k:8d}: {tp:8.3f}  {tg:8.3f}  {ratio(tp + tg, previous)}")
            previous = tp + tg


if __name__ == "__main__":
    main()
