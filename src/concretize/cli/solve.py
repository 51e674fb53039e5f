"""`concretize solve`: an optimal plan (or one cheaper than a bound)."""

from __future__ import annotations

import argparse
import sys

from concretize.cli.options import planner_option, positive_float, positive_int
from concretize.errors import EXIT_NEGATIVE, EXIT_OK, EXIT_PARTIAL


def cmd_solve(args: argparse.Namespace) -> int:
    from concretize.cli.progress import Ticker
    from concretize.outputs import prepare_file
    from concretize.planning.backends import Instance, make_planner
    from concretize.planning.outcome import Budget, Status
    from concretize.strips.pddl_io import parse_domain, parse_problem
    from concretize.strips.plans import plan_to_text

    out = prepare_file(args.out, [args.domain, args.problem]) if args.out else None
    domain = parse_domain(args.domain)
    problem = parse_problem(args.problem, domain)
    planner = make_planner(args.planner)
    what = f"a plan cheaper than {args.bound}" if args.bound is not None else "an optimal plan"
    budget = Budget.within(args.time_limit, args.memory_limit)
    with Ticker(lambda: f"solve: searching {what} ({args.planner})"):
        outcome = planner.solve(Instance(domain, problem), bound=args.bound, budget=budget)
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
    unit = not (domain.has_action_costs and problem.metric)
    text = plan_to_text(result.plan, result.cost, unit)
    if out is not None:
        out.write(text)
        print(f"wrote {args.out} ({len(result.steps)} steps, cost {result.cost})")
    else:
        sys.stdout.write(text)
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
