"""`concretize traces`: teacher traces, optimal plans in M* projected onto M~."""

from __future__ import annotations

import argparse
from pathlib import Path

from concretize.cli.options import force_option, memory_option, planner_option, time_option
from concretize.errors import EXIT_OK, EXIT_PARTIAL


def cmd_traces(args: argparse.Namespace) -> int:
    from concretize.api import make_traces
    from concretize.cli.progress import Ticker
    from concretize.outputs import MARKER
    from concretize.traces.dropped import init_facts_needed

    at = {"name": "", "k": 0}

    def working_on(name: str) -> None:
        at["name"], at["k"] = name, at["k"] + 1

    verb = "solving" if args.plans is None else "checking that the plan is optimal:"
    of = len(args.problems)
    with Ticker(lambda: f"traces: {verb} '{at['name']}' in M* ({at['k']} of {of})"):
        made = make_traces(args.domain, args.remove, args.problems, plans=args.plans, out=args.out,
                           force=args.force, planner=args.planner, time_limit=args.time_limit,
                           memory_limit=args.memory_limit, progress=working_on)  # fmt: skip
    traces, names = made.traces, made.removed
    if made.stop_reason is not None:
        print(f"partial: traces stopped at its {made.stop_reason} at problem '{made.stopped_at}'; "
              f"{len(traces)} of {made.problems} trace(s) made, not made: {' '.join(made.not_made)}")  # fmt: skip
        if not traces:
            print(f"nothing written to {args.out}")
            return EXIT_PARTIAL
    origin = "given, optimal in M*" if made.given else "solved in M*"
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
    return EXIT_OK if made.stop_reason is None else EXIT_PARTIAL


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
