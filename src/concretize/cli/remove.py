"""`concretize remove`: M~ from M*, a domain (and problems) without some predicates."""

from __future__ import annotations

import argparse

from concretize.cli.options import force_option
from concretize.errors import EXIT_OK


def cmd_remove(args: argparse.Namespace) -> int:
    from concretize.api import remove

    done = remove(args.domain, args.predicates, args.problems, out=args.out, force=args.force)
    print(f"wrote {done.directory / 'domain.pddl'} (without {', '.join(sorted(done.removed))})")
    for name in done.problems:
        print(f"wrote {done.directory / name}")
    return EXIT_OK


def register(sub) -> None:
    p = sub.add_parser(
        "remove",
        help="write M~: a domain (and problems) without some predicates",
        description="Project a domain and problems onto fewer predicates (docs/spec.md §1).",
    )
    p.add_argument("--predicates", required=True, metavar="P,Q", help="comma-separated predicates to remove")
    p.add_argument("domain", metavar="DOMAIN", help="the complete domain M*")
    p.add_argument("problems", metavar="PROBLEM", nargs="*", help="problems to project")
    p.add_argument("--out", required=True, metavar="DIR", help="output directory")
    force_option(p)
    p.set_defaults(func=cmd_remove)
