"""The example domains embedded in the package (`concretize/data/`)."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from concretize.strips.model import Domain, Problem
from concretize.strips.plans import Plan


def data_path(*parts: str) -> Path:
    """Path of a file shipped in `concretize/data`."""
    return Path(str(resources.files("concretize").joinpath("data", *parts)))


def demonstrations(folder: str, names: tuple[str, ...] | list[str], domain: Domain) -> list[tuple[str, Problem, Plan]]:
    """The embedded teacher demonstrations `folder/NAME.pddl` with `folder/NAME.plan`."""
    from concretize.strips.pddl_io import parse_problem
    from concretize.strips.plans import read_plan

    result = []
    for name in names:
        problem = parse_problem(data_path(folder, f"{name}.pddl"), domain)
        result.append((name, problem, read_plan(data_path(folder, f"{name}.plan"), domain, problem)))
    return result
