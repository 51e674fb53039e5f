"""`concretize traces`: teacher traces, optimal plans in M* projected onto M~."""

from __future__ import annotations

import argparse
from pathlib import Path

from concretize.cli.options import force_option, memory_option, planner_option, time_option
from concretize.errors import EXIT_OK, EXIT_PARTIAL, InputError


def cmd_traces(args: argparse.Namespace) -> int:
    from concretize.cli.progress import Ticker
    from concretize.outputs import MARKER, prepare_dir
    from concretize.planning.backends import make_planner
    from concretize.planning.outcome import Budget
    from concretize.strips.pddl_io import parse_domain, parse_problem
    from concretize.strips.plans import read_plan
    from concretize.traces.dropped import init_facts_needed
    from concretize.traces.projection import check_removable, parse_predicate_list
    from concretize.traces.teacher import TracesStopped, demonstrated_traces, teacher_traces, write_trace_dir

    names = parse_predicate_list(args.remove)
    out = prepare_dir(args.out, "traces", [args.domain, *args.problems, args.plans], args.force)
    domain = parse_domain(args.domain)
    stems = [Path(p).stem for p in args.problems]
    if len(set(stems)) != len(stems):
        raise InputError("two problem files have the same name; trace names must be unique")
    if "domain" in stems:
        file = args.problems[stems.index("domain")]
        raise InputError("a problem file may not be called domain.pddl (the name of the projected domain)", file=file)
    for file, stem in zip(args.problems, stems, strict=True):
        if stem.startswith("."):
            raise InputError("a problem file's name may not start with '.' (hidden files are not read)", file=file)
    if args.plans is not None and not Path(args.plans).is_dir():
        raise InputError("no such directory (--plans names the directory of the teacher's plans)", file=args.plans)
    problems = [(p, parse_problem(p, domain)) for p in args.problems]
    check_removable(domain, names, problems, domain_file=args.domain)
    named = [(Path(p).stem, problem) for p, problem in problems]
    planner = make_planner(args.planner)
    at = {"name": "", "k": 0}

    def working_on(name: str) -> None:
        at["name"], at["k"] = name, at["k"] + 1

    budget = Budget.within(args.time_limit, args.memory_limit)
    verb = "solving" if args.plans is None else "checking that the plan is optimal:"
    ticker = Ticker(lambda: f"traces: {verb} '{at['name']}' in M* ({at['k']} of {len(named)})")
    stopped = None
    try:
        if args.plans is None:
            origin = "solved in M*"
            with ticker:
                incomplete, traces = teacher_traces(domain, names, named, planner, working_on, budget)
        else:
            origin = "given, optimal in M*"
            demos = []
            for name, problem in named:
                plan_file = Path(args.plans) / f"{name}.plan"
                if not plan_file.exists():
                    raise InputError(f"no teacher's plan for problem '{name}' (--plans {args.plans})",
                                     file=str(plan_file))  # fmt: skip
                demos.append((name, problem, read_plan(plan_file, domain, problem)))
            with ticker:
                incomplete, traces = demonstrated_traces(domain, names, demos, planner, working_on, budget)
    except TracesStopped as stop:
        stopped, incomplete, traces = stop, stop.incomplete, stop.traces
        left = [n for n, _ in named[len(traces) :]]
        print(f"partial: traces stopped at its {stop.reason} at problem '{stop.name}'; "
              f"{len(traces)} of {len(named)} trace(s) made, not made: {' '.join(left)}")  # fmt: skip
        if not traces:
            print(f"nothing written to {args.out}")
            return EXIT_PARTIAL
    partial = None if stopped is None else {"stop_reason": stopped.reason, "not_made": left}
    write_trace_dir(out, incomplete, traces, removed=names, partial=partial)
    for t in traces:
        print(f"{t.name}: {len(t.plan)} steps, cost {t.cost} ({origin})")
        if t.dropped.facts:
            print(f"    {dropped_line(t.dropped)}")
    print(f"wrote {len(traces)} trace(s) and domain.pddl (M~ without {', '.join(sorted(names))}) to {args.out}")
    needed = init_facts_needed({t.name: t.dropped for t in traces})
    if any(t.dropped.facts for t in traces):
        print(
            f"start facts of removed predicates dropped: learning guesses them back, --init-facts N per trace; "
            f"--init-facts {needed} covers the ones the plans need (recorded in {Path(args.out) / MARKER})"
        )
    return EXIT_OK if stopped is None else EXIT_PARTIAL


SHOWN_FACTS = 8  # dropped facts listed per trace; .concretize.json has them all


def dropped_line(dropped) -> str:
    """What projection dropped from one trace's start state, and which of it the plan needs."""
    facts = list(dropped.facts)
    shown = " ".join(facts[:SHOWN_FACTS])
    if len(facts) > SHOWN_FACTS:
        shown += f" ... ({len(facts) - SHOWN_FACTS} more)"
    line = f"dropped {len(facts)} start fact(s) of removed predicates: {shown}; "
    if not dropped.needed:
        return line + "the plan needs none of them"
    uses = ", ".join(f"step {n.step} {n.action} needs {n.fact}" for n in dropped.needed[:SHOWN_FACTS])
    return line + f"the plan needs {len(dropped.needed)} ({uses})"


def register(sub) -> None:
    p = sub.add_parser(
        "traces",
        help="write teacher traces: optimal plans in M*, projected onto M~",
        description="Write a trace directory: domain.pddl (M~), NAME.pddl (projected problem), NAME.plan. "
        "Each problem is solved optimally in the complete domain, or with --plans its given plan is "
        "checked to be executable and optimal there. A problem often has several optimal plans; "
        "which one a planner returns is its tie-break, and the candidate models learned depend on "
        "which one the teacher showed.",
    )
    p.add_argument("--domain", required=True, metavar="DOMAIN", help="the complete domain M*")
    p.add_argument("--remove", required=True, metavar="P,Q", help="comma-separated predicates to remove")
    p.add_argument("problems", metavar="PROBLEM", nargs="+", help="problems of the complete domain")
    p.add_argument(
        "--plans",
        metavar="DIR",
        help="take the teacher's plan of each problem NAME.pddl from DIR/NAME.plan instead of solving it "
        "(it must be executable and optimal in M*)",
    )
    p.add_argument("--out", required=True, metavar="DIR", help="trace directory to write")
    force_option(p)
    time_option(p, "stop after T seconds: the traces made so far are written, marked partial (exit 3)")
    memory_option(p, "stop past MIB mebibytes of peak memory: the traces made so far are written, marked "
                  "partial (exit 3)")  # fmt: skip
    planner_option(p)
    p.set_defaults(func=cmd_traces)
