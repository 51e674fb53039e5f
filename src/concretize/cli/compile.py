"""`concretize compile`: the candidate worlds compiled into one Probabilistic-FF problem (through
`api.compile_pff`)."""

from __future__ import annotations

import argparse

from concretize.cli.options import finite_float, force_option, memory_option, time_option
from concretize.cli.plan import add_world_options, check_plan_options, robust_settings
from concretize.errors import EXIT_OK, EXIT_PARTIAL


def cmd_compile(args: argparse.Namespace) -> int:
    from concretize.api import compile_pff
    from concretize.errors import SettingError
    from concretize.planning.outcome import BudgetStop
    from concretize.robust.compile_pff import PFF_LIMITS

    check_plan_options(args, search=False)
    header = f"; Written by `concretize compile` from {args.candidates} and {args.problem} (Probabilistic-FF input)."
    try:
        done = compile_pff(args.candidates, args.problem, args.out, args.threshold, robust_settings(args),
                           plan=args.plan, time_limit=args.time_limit, force=args.force, header=header)  # fmt: skip
    except BudgetStop as stop:
        print(f"partial: compile stopped at its {stop.reason}; nothing written to {args.out}")
        return EXIT_PARTIAL
    except SettingError as exc:
        raise (exc.as_option() if exc.setting in ("max_worlds", "samples") else exc) from None
    compiled = done.compiled
    sizes = f"{len(compiled.actions)} actions, {len(compiled.cpts)} uncertain initial facts"
    print(f"wrote {done.domain_file} and {done.problem_file}: {sizes}")
    for warning in done.warnings:
        print(f"warning: {warning}")
    if done.plan_steps is not None:
        init = compiled.actions[0].name
        print(f"{args.plan}: P(goal) = {done.p_compiled:.6f} in the compiled problem (after {init}),")
        print(f"  {done.p_worlds:.6f} over the worlds (Theorem 5); threshold {args.threshold:g}")
        if done.plan_steps + 1 > PFF_LIMITS["plan length"]:
            print(f"warning: {done.plan_steps + 1} steps exceed Probabilistic-FF's plan length limit")
    return EXIT_OK


def register(sub) -> None:
    p = sub.add_parser(
        "compile",
        help="write the compiled conformant probabilistic problem (Probabilistic-FF input)",
        description="The paper's compilation (III.H, docs/spec.md §7) of the candidate worlds into one conformant "
        "probabilistic problem in Probabilistic-FF's language: DIR/domain.pddl and DIR/problem.pddl. With --plan, "
        "evaluate a plan on the written problem (Theorem 5: the same probability as over the worlds).",
    )
    p.add_argument("--candidates", required=True, metavar="DIR", help="candidate directory written by learn")
    add_world_options(p)
    p.add_argument("--threshold", required=True, type=finite_float, metavar="RHO", help="goal probability threshold")
    p.add_argument("--out", required=True, metavar="DIR", help="directory to write domain.pddl and problem.pddl")
    force_option(p)
    p.add_argument("--plan", metavar="PLAN", help="a plan (without the initialising action) to evaluate")
    time_option(p, "stop after T seconds of building the worlds and compiling them (exit 3, nothing written)")
    memory_option(p, "stop past MIB mebibytes of peak memory (exit 3, nothing written)")
    p.set_defaults(func=cmd_compile)
