"""`concretize load-traces DIR`: reads and checks a trace directory, for the bad-input tests.

No command of the CLI reads a trace directory yet, so the tests add this one through
the CLI's `COMMAND_MODULES` hook; it runs `load_trace_dir` behind `main()`'s error handling.
"""

from __future__ import annotations

import argparse


def register(subparsers) -> None:
    """Add the `load-traces` subcommand."""
    p = subparsers.add_parser("load-traces", help="read and check a trace directory (SPEC 2)")
    p.add_argument("directory", metavar="DIR")
    p.set_defaults(func=_load)


def _load(args: argparse.Namespace) -> int:
    from concretize.traces import load_trace_dir

    domain, traces = load_trace_dir(args.directory)
    print(f"{args.directory}: {len(traces)} trace(s) of domain '{domain.name}'")
    return 0
