"""Time to read PDDL: the whole IPC test corpus, against the bare grammar in the same run.

Reading a file is on the hot paths of the tests and benchmarks (every trace directory,
every candidate directory). Per round, the 23 domains and their problems of
src/concretize/data/ipc are read as text once, then timed phase by phase:

- `strip`: each domain lower-cased with its comments blanked out, the one linear text
  pass that came before the rewrite, as the reference;
- `rewrite`: the same, then `pddl_compat`'s rewrite of each domain (what the `pddl`
  package refuses, rewritten line for line);
- `grammar`: the `pddl` grammar's parse of the rewritten domains and of the problems
  (the one Lark parser, built once), the cost no reader of this grammar avoids;
- `read`: `parse_domain_text` and `parse_problem_text`, everything (rewrite, parse,
  checks, the package's transformer, conversion, model checks).

It prints the median time per round of each phase and the ratios rewrite / strip,
rewrite / grammar and read / grammar. Run from the repository root, in the project's
virtualenv:

    python benchmarks/parsing.py [--rounds N]
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

from concretize.data import data_path
from concretize.strips.pddl_compat import readable_domain
from concretize.strips.pddl_io import _grammar, _strip_comments, parse_domain_text, parse_problem_text

IPC = data_path("ipc")


def corpus() -> list[tuple[str, str, list[str]]]:
    """(name, domain text, problem texts) of every domain of the IPC corpus."""
    result = []
    for d in sorted(p for p in IPC.iterdir() if (p / "domain.pddl").is_file()):
        problems = [p.read_text() for p in sorted(d.glob("*.pddl")) if p.name != "domain.pddl"]
        result.append((d.name, (d / "domain.pddl").read_text(), problems))
    return result


def median_seconds(work: Callable[[], object], rounds: int) -> float:
    times = []
    for _ in range(rounds):
        start = time.perf_counter()
        work()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--rounds", type=int, default=7)
    args = parser.parse_args()

    files = corpus()
    texts = [t for _, domain, problems in files for t in (domain, *problems)]
    grammar = _grammar()
    rewritten = [readable_domain(_strip_comments(domain)).text for _, domain, _ in files]
    problems = [_strip_comments(p) for _, _, ps in files for p in ps]

    def read() -> None:
        for name, domain_text, problem_texts in files:
            domain = parse_domain_text(domain_text, name)
            for text in problem_texts:
                parse_problem_text(text, domain, name)

    read()  # warm-up: imports, the grammar built once
    phases = {
        "strip": lambda: [_strip_comments(domain) for _, domain, _ in files],
        "rewrite": lambda: [readable_domain(_strip_comments(domain)) for _, domain, _ in files],
        "grammar": lambda: [grammar.parse(t, start="domain") for t in rewritten]
        + [grammar.parse(t, start="problem") for t in problems],
        "read": read,
    }
    seconds = {name: median_seconds(work, args.rounds) for name, work in phases.items()}

    size = sum(map(len, texts))
    print(f"IPC corpus: {len(files)} domains, {len(problems)} problems, {size / 1000:.0f} kB; "
          f"median of {args.rounds} rounds (other work may be running: compare the ratios)")
    for name, s in seconds.items():
        print(f"  {name:8s} {s * 1000:9.2f} ms per round")
    print(f"  rewrite / strip    {seconds['rewrite'] / seconds['strip']:7.2f}")
    print(f"  rewrite / grammar  {seconds['rewrite'] / seconds['grammar']:7.3f}")
    print(f"  read / grammar     {seconds['read'] / seconds['grammar']:7.2f}")
    print(f"  Lark parsers built: {_grammar.cache_info().misses}")


if __name__ == "__main__":
    main()
