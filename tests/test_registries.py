"""The registries of plug-ins: every registered planner on a small case, and a planner made from its line alone.

As pyperplan's coverage test runs every search it knows, these run every entry of a registry, so that a new
planner is tested by being registered.
"""

from __future__ import annotations

import pytest

from concretize.cli import build_parser
from concretize.errors import InputError
from concretize.planning import PLANNERS
from concretize.planning.backends import BuiltinPlanner, Instance, make_planner
from concretize.planning.outcome import Status
from concretize.strips.pddl_io import parse_domain, parse_problem

from conftest import ipc


@pytest.fixture(scope="module")
def rovers_p03() -> Instance:
    domain = parse_domain(ipc("rovers"))
    return Instance(domain, parse_problem(ipc("rovers", "p03.pddl"), domain))


@pytest.mark.parametrize("name", list(PLANNERS))
def test_every_registered_planner_finds_the_optimum_and_proves_none_below(name, rovers_p03):
    planner = make_planner(name)
    try:
        assert planner.name == name
        found = planner.solve(rovers_p03)
        assert found.status is Status.PLAN and found.answer().cost == 11  # rovers p03's optimum
        assert planner.solve(rovers_p03, bound=11).status is Status.NONE
        assert planner.calls >= 1
    finally:
        planner.close()


class Halving(BuiltinPlanner):
    """A planner of a test's own, registered by its line alone."""

    name = "halving"


def test_a_planner_is_made_from_its_registry_line(monkeypatch, rovers_p03):
    monkeypatch.setitem(PLANNERS, "halving", (f"{__name__}:Halving", "a test's planner (halving)"))
    planner = make_planner("halving")
    assert isinstance(planner, Halving) and planner.solve(rovers_p03).answer().cost == 11
    learn = build_parser()._subparsers._group_actions[0].choices["learn"]
    [option] = [a for a in learn._actions if "--planner" in a.option_strings]
    assert "halving" in option.choices and "a test's planner (halving)" in option.help
    with pytest.raises(InputError, match=r"unknown planner 'nope'.*halving"):
        make_planner("nope")
