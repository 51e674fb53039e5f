"""Shared fixtures: paths to the IPC corpus (`src/concretize/data/ipc`) and the embedded examples."""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
IPC = ROOT / "src" / "concretize" / "data" / "ipc"  # the package's copy, the only one


def ipc(domain: str, file: str = "domain.pddl") -> Path:
    return IPC / domain / file


@pytest.fixture(scope="session")
def packing():
    """The embedded packing domain (complete) and its paper problem."""
    from concretize.data import data_path
    from concretize.strips.pddl_io import parse_domain, parse_problem

    domain = parse_domain(data_path("packing", "domain.pddl"))
    return domain, parse_problem(data_path("packing", "paper.pddl"), domain)
