"""`concretize evaluate`: a plan judged in the true model M* (through `api.evaluate`)."""

from __future__ import annotations

import argparse
import json

from concretize.cli.options import memory_option, planner_option, time_option
from concretize.errors import EXIT_NEGATIVE, EXIT_OK, EXIT_PARTIAL


def cmd_evaluate(args: argparse.Namespace) -> int:
    from concretize.api import evaluate

    plan, ev = evaluate(args.true_domain, args.problem, args.plan, planner=args.planner,
                        time_limit=args.time_limit, memory_limit=args.memory_limit)  # fmt: skip
    code = (EXIT_OK if ev.success_ge else EXIT_NEGATIVE) if ev.optimum_stopped is None else EXIT_PARTIAL
    if args.json:
        print(json.dumps(ev.to_json()))
    else:
        print(f"{args.plan}: {len(plan)} steps, cost {ev.cost}")
        print(f"  generous execution: {'goal reached' if ev.success_ge else 'goal NOT reached'}")
        if ev.success_strict:
            print("  strict execution: every step applicable, goal reached")
        elif not len(plan):
            print("  strict execution: no steps, goal NOT reached")
        elif ev.failed_step is None:
            print("  strict execution: every step applicable, goal NOT reached")
        else:
            print(f"  strict execution: step {ev.failed_step} {ev.failed_action} fails, unmet {' '.join(ev.unmet)}")
        if ev.optimum_stopped is not None:
            print(f"  optimal cost unknown: its search stopped at the {ev.optimum_stopped}")
        elif ev.optimal_cost is None:
            print("  the problem has no plan in this model")
        elif ev.cost_increase is None:
            print(f"  optimal cost {ev.optimal_cost}: no cost increase, the plan does not reach the goal")
        else:
            print(f"  optimal cost {ev.optimal_cost}: cost increase {ev.cost_increase:+d}")
    return code


def register(sub) -> None:
    p = sub.add_parser(
        "evaluate",
        help="judge a plan in the true model M*",
        description="Execute a plan in the complete model from the complete problem's initial state: success under "
        "generous and strict semantics (first failing step and its unmet precondition), cost against the optimal "
        "cost in M*. Exit codes: 0 the plan reaches the goal under GE, 1 it does not, 2 bad input, 3 a limit "
        "stopped the search for the optimal cost.",
    )
    p.add_argument("--true-domain", required=True, metavar="M*.pddl", help="the complete domain")
    p.add_argument("--problem", required=True, metavar="P.pddl", help="the complete (unprojected) problem")
    p.add_argument("--plan", required=True, metavar="PLAN", help="the plan to judge (IPC format)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    time_option(p, "stop the search for the optimal cost after T seconds: it is unknown (exit 3)")
    memory_option(p, "stop the search for the optimal cost past MIB mebibytes of peak memory (exit 3)")
    planner_option(p, "planner of the optimal cost in M*", "auto")
    p.set_defaults(func=cmd_evaluate)
