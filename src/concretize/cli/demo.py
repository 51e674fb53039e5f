"""`concretize demo`: the paper's packing story, or with --visual the robot packing scenario."""

from __future__ import annotations

import argparse

from concretize.cli.options import planner_option


def cmd_demo(args: argparse.Namespace) -> int:
    if args.visual:
        from concretize.demos.visual import run_visual_demo

        return run_visual_demo(args.out, planner_name=args.planner)
    from concretize.demos.packing_demo import run_demo

    return run_demo(planner_name=args.planner)


def register(sub) -> None:
    p = sub.add_parser(
        "demo",
        help="run the paper's packing example end to end",
        description="Run the paper's packing example (Fig. 1): the plan that is optimal "
        "in the incomplete model, and what happens when it runs in the true model.",
    )
    planner_option(p)
    p.add_argument("--visual", action="store_true", help="draw the robot packing scenario (Fig. 3) instead")
    p.add_argument("--out", default=".", metavar="DIR", help="with --visual: directory for the pictures (default: .)")
    p.set_defaults(func=cmd_demo)
