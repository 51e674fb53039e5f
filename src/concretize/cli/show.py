"""`concretize show`: draw what the robot does when it executes a plan."""

from __future__ import annotations

import argparse

from concretize.errors import EXIT_OK


def cmd_show(args: argparse.Namespace) -> int:
    from concretize.demos.visual import picture_outputs, render_plan, storyboard
    from concretize.errors import InputError
    from concretize.strips.pddl_io import parse_domain, parse_problem
    from concretize.strips.plans import read_plan

    pictures = picture_outputs(args.out, [args.domain, args.problem, args.plan])
    domain = parse_domain(args.domain)
    problem = parse_problem(args.problem, domain)
    plan = read_plan(args.plan, domain, problem)
    try:
        board = storyboard(domain, problem, plan)
    except InputError as exc:
        raise exc.located(args.domain) from None
    for path in render_plan(board, pictures):
        print(f"wrote {path}")
    print(
        f"{len(plan)} steps, {len(board.frames)} frames; {board.violations} not applicable; "
        f"goal {'reached' if board.reaches_goal else 'NOT reached'}"
    )
    return EXIT_OK


def register(sub) -> None:
    p = sub.add_parser(
        "show",
        help="draw a packing plan as a strip of frames (PNG) and an animation (GIF)",
        description="Execute a plan with generous execution in DOMAIN and draw every state: frame 0 is the start, "
        "frame k the state after step k, captioned with it. Items are yellow with '!' when fragile (the domain "
        "has not_fragile and the item lacks it), blue when sturdy; a step that is not applicable (in the complete "
        "domain, a violated constraint) is red with its unmet preconditions. --out x.png writes x.png (the strip) "
        "and x.gif (the animation). For domains with types item and box (robot packing, packing).",
    )
    p.add_argument("--domain", required=True, metavar="DOMAIN", help="the model to execute the plan in (e.g. M*)")
    p.add_argument("--problem", required=True, metavar="PROBLEM")
    p.add_argument("--plan", required=True, metavar="PLAN", help="IPC plan file")
    p.add_argument("--out", required=True, metavar="FILE.png", help="strip FILE.png and animation FILE.gif")
    p.set_defaults(func=cmd_show)
