"""`concretize remove`: M~ from M*, a domain (and problems) without some predicates."""

from __future__ import annotations

import argparse
from pathlib import Path

from concretize.cli.options import force_option
from concretize.errors import EXIT_OK, InputError


def cmd_remove(args: argparse.Namespace) -> int:
    from concretize.outputs import prepare_dir
    from concretize.strips.pddl_io import domain_to_pddl, parse_domain, parse_problem, problem_to_pddl
    from concretize.traces.projection import check_removable, parse_predicate_list, project_domain, project_problem

    names = parse_predicate_list(args.predicates)
    out = prepare_dir(args.out, "remove", [args.domain, *args.problems], args.force)
    seen: dict[str, str] = {}
    for file in args.problems:
        base = Path(file).name
        if base == "domain.pddl":
            raise InputError(
                "a problem file may not be called domain.pddl (the name of the projected domain)", file=file
            )
        if base.startswith("."):
            raise InputError("a problem file's name may not start with '.' (hidden files are not read)", file=file)
        if base in seen:
            raise InputError(f"{seen[base]} has the same file name; both would be written to {base}", file=file)
        seen[base] = file
    domain = parse_domain(args.domain)
    problems = [(str(p), parse_problem(p, domain)) for p in args.problems]
    check_removable(domain, names, problems, domain_file=args.domain)
    # Every input is checked: only now is anything written, all at once.
    incomplete = project_domain(domain, names)
    files = {"domain.pddl": domain_to_pddl(incomplete)}
    for file, problem in problems:
        files[Path(file).name] = problem_to_pddl(project_problem(problem, names), incomplete)
    written = out.write(files)
    print(f"wrote {written / 'domain.pddl'} (without {', '.join(sorted(names))})")
    for name in list(files)[1:]:
        print(f"wrote {written / name}")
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
