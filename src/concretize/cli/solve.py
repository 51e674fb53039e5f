"""`concretize solve`: an optimal plan (or one cheaper than a bound)."""

from __future__ import annotations

import argparse
import sys

from concretize.cli.options import planner_option, positive_float, positive_int
from concretize.errors import EXIT_NEGATIVE, EXIT_OK, EXIT_PARTIAL


def cmd_solve(args: argparse.Namespace) -> int:
    from concretize.api import solve
    from concretize.cli.progress import Ticker
    from concretize.planning.outcome import Status

    what = f"a plan cheaper than {args.bound}" if args.bound is not None else "an optimal plan"
    with Ticker(lambda: f"solve: searching {what} ({args.planner})"):
        solved = solve(args.domain, args.problem, planner=args.planner, bound=args.bound, time_limit=args.time_limit,
                       memory_limit=args.memory_limit, out=args.out)  # fmt: skip
    outcome = solved.outcome
    if outcome.status in (Status.TIME, Status.MEMORY):
        limit = f"time limit of {args.time_limit:g} s" if outcome.status is Status.TIME else (
            f"memory limit of {args.memory_limit} MiB")  # fmt: skip
        print(f"partial: the search stopped at its {limit} without a plan (none proven either)")
        return EXIT_PARTIAL
    result = outcome.answer()
    if result is None:
        what = f"no plan cheaper than {args.bound}" if args.bound is not None else "the problem is unsolvable"
        print(what)
        return EXIT_NEGATIVE
    if solved.file is not None:
        print(f"wrote {args.out} ({len(result.steps)} steps, cost {result.cost})")
    else:
        sys.stdout.write(solved.text)
    return EXIT_OK


def register(sub) -> None:
    p = sub.add_parser(
        "solve",
        help="find an optimal plan",
        description="Find an optimal plan (or, with --bound B, a plan cheaper than B).",
    )
    p.add_argument("domain", metavar="DOMAIN")
    p.add_argument("problem", metavar="PROBLEM")
    p.add_argument("--bound", type=int, default=None, metavar="B", help="only plans cheaper than B")
    p.add_argument("--out", metavar="PLAN", help="write the plan here instead of to stdout")
    p.add_argument("--time-limit", type=positive_float, default=None, metavar="T",
                   help="stop the search after T seconds (exit 3, no plan)")  # fmt: skip
    p.add_argument("--memory-limit", type=positive_int, default=None, metavar="MIB",
                   help="stop the search past MIB mebibytes of memory (exit 3, no plan)")  # fmt: skip
    planner_option(p)
    p.set_defaults(func=cmd_solve)
