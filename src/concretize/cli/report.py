"""`concretize report`: Table 1 and Fig. 2 from results files."""

from __future__ import annotations

import argparse

from concretize.cli.bench import warn
from concretize.errors import EXIT_OK


def cmd_report(args: argparse.Namespace) -> int:
    from concretize.evaluation.report import write_report

    for path in write_report(args.results, args.out, warn=warn):
        print(f"wrote {path}")
    return EXIT_OK


def register(sub) -> None:
    p = sub.add_parser(
        "report",
        help="write Table 1 and Fig. 2 from results files",
        description="Table 1 with the paper's columns (Markdown and CSV, the paper's own figures beside ours) "
        "and Fig. 2 (candidate models against the number of traces, PNG and SVG). Several files (or a directory "
        "of *.jsonl files, e.g. the shards of a suite) are merged: a pair found twice with different results is "
        "an error, an exact copy counts once.",
    )
    p.add_argument("results", nargs="+", metavar="FILE.jsonl|DIR")
    p.add_argument("--out", required=True, metavar="DIR")
    p.set_defaults(func=cmd_report)
