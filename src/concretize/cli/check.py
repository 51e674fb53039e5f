"""`concretize check`: PDDL files and plans checked (a plan executed under GE and strict semantics)."""

from __future__ import annotations

import argparse

from concretize.errors import EXIT_NEGATIVE, EXIT_OK


def cmd_check(args: argparse.Namespace) -> int:
    from concretize.api import check

    def read(checked) -> None:  # each file's line as soon as it is read, before the next one is
        if checked.problem is None:
            domain = checked.domain
            print(f"{args.domain}: domain '{domain.name}', {len(domain.operators)} actions, "
                  f"{len(domain.predicates)} predicates")  # fmt: skip
        else:
            print(f"{args.problem}: problem '{checked.problem.name}', {len(checked.problem.objects)} objects")

    checked = check(args.domain, args.problem, args.plan, progress=read)
    ev, plan = checked.evaluation, checked.plan
    if ev is None:
        return EXIT_OK
    if ev.success_strict:
        strict = "valid"
    elif not len(plan):
        strict = "no steps, goal not reached"
    elif ev.failed_step is None:
        strict = "every step applicable, goal not reached"
    else:
        strict = f"step {ev.failed_step} {ev.failed_action} fails, unmet {' '.join(ev.unmet)}"
    ge = "valid" if ev.success_ge else "goal not reached"
    print(f"{args.plan}: {len(plan)} steps, cost {ev.cost}; GE: {ge}; strict: {strict}")
    return EXIT_OK if ev.success_ge else EXIT_NEGATIVE


def register(sub) -> None:
    p = sub.add_parser(
        "check",
        help="validate a domain, a problem and a plan",
        description="Parse and validate PDDL files; with a plan, execute it (GE and strict).",
    )
    p.add_argument("domain", metavar="DOMAIN")
    p.add_argument("problem", metavar="PROBLEM", nargs="?")
    p.add_argument("--plan", metavar="PLAN")
    p.set_defaults(func=cmd_check)
