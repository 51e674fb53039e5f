"""`concretize run`: learn candidate models from traces, then plan robustly (`learn` followed by `plan`)."""

from __future__ import annotations

import argparse

from concretize.cli.options import force_option
from concretize.cli.plan import add_plan_options, plan_on, plan_outputs
from concretize.cli.signals import interrupted_exit_code
from concretize.errors import EXIT_PARTIAL


def cmd_run(args: argparse.Namespace) -> int:
    from concretize.cli.learn import learn_from_args
    from concretize.outputs import commit, prepare_dir

    inputs = [args.traces, args.domain, args.problem]
    outputs = plan_outputs(args, inputs)
    for o in outputs:
        o.defer()  # the plan, its report and the candidates are written together, as one unit
    also = ()
    if args.candidates_out:
        also = (prepare_dir(args.candidates_out, "learn", inputs, args.force).defer(),)
    result = learn_from_args(args, out=also[0] if also else None)
    s = result.stats
    if s.interrupted:
        commit(*also, deferred=True)
        print(f"learning interrupted after {s.models_searched} models; no plan made")
        if also:
            print(f"wrote the partial candidate set to {args.candidates_out}")
        return interrupted_exit_code()
    done = "complete" if result.complete else f"stopped: {s.stop_reason}, candidates not proven minimal"
    print(
        f"learned {len(result.candidates)} candidate model(s) from {len(result.traces)} trace(s): "
        f"{s.models_searched} models searched, {s.seconds:.2f} s ({done})"
    )
    if not result.complete and not result.candidates:  # a budget stopped learning before any candidate
        commit(*also, deferred=True)
        print(f"partial: learning stopped ({s.stop_reason}) before it found a candidate; no plan made"
              + (f"; wrote the partial candidate set to {args.candidates_out}" if also else ""))  # fmt: skip
        return EXIT_PARTIAL
    code = plan_on(result, args, outputs, also)
    return code if result.complete else EXIT_PARTIAL


def register(sub) -> None:
    from concretize.cli.learn import add_learn_options

    p = sub.add_parser(
        "run",
        help="learn candidate models from traces, then plan robustly",
        description="`concretize learn` followed by `concretize plan`: the trace directory carries M~ as "
        "domain.pddl, the problem is projected. --time-limit bounds the learning, --plan-time-limit the planning. "
        "Exit codes as for plan; 3 also when a budget stopped the learning.",
    )
    p.add_argument("--domain", metavar="INCOMPLETE.pddl", help="M~ (default: the trace directory's domain.pddl)")
    p.add_argument("--traces", required=True, metavar="DIR", help="trace directory")
    p.add_argument("--candidates-out", metavar="DIR", help="also write the learned candidate set here")
    force_option(p, "--candidates-out")
    add_learn_options(p)
    add_plan_options(p, time_limit_flag="--plan-time-limit")
    p.set_defaults(func=cmd_run)
