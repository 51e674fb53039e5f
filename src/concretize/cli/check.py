"""`concretize check`: PDDL files and plans checked (a plan executed under GE and strict semantics)."""

from __future__ import annotations

import argparse

from concretize.errors import EXIT_NEGATIVE, EXIT_OK, InputError


def cmd_check(args: argparse.Namespace) -> int:
    from concretize.planning.grounding import ground
    from concretize.planning.plan_evaluation import evaluate_plan
    from concretize.strips.pddl_io import parse_domain, parse_problem
    from concretize.strips.plans import read_plan

    domain = parse_domain(args.domain)
    print(
        f"{args.domain}: domain '{domain.name}', {len(domain.operators)} actions, {len(domain.predicates)} predicates"
    )
    if args.problem:
        problem = parse_problem(args.problem, domain)
        if domain.has_action_costs and problem.metric:
            ground(domain, problem)  # every reachable action's cost must have a value in the problem
        print(f"{args.problem}: problem '{problem.name}', {len(problem.objects)} objects")
        if args.plan:
            plan = read_plan(args.plan, domain, problem)
            ev = evaluate_plan(domain, problem, plan)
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
    elif args.plan:
        raise InputError("--plan needs --problem")
    return EXIT_OK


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
