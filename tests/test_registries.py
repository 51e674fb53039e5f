"""The registries of plug-ins: every registered search method and planner on small cases, and a method and a
planner used from their registry line alone.

As pyperplan's coverage test runs every search it knows, these run every entry of a registry, so that a new
planner is tested by being registered.
"""

from __future__ import annotations

import sys
from dataclasses import replace
from types import ModuleType

import pytest

from concretize.api import learn
from concretize.cli import build_parser
from concretize.errors import InputError
from concretize.learning.methods import METHODS, search_method
from concretize.learning.methods.base import SearchMethod
from concretize.learning.methods.sample_based import sample_based
from concretize.learning.settings import LearnSettings
from concretize.planning import PLANNERS
from concretize.planning.astar import astar
from concretize.planning.backends import BuiltinPlanner, Instance, make_planner
from concretize.planning.outcome import UNLIMITED, Budget, Outcome, PlanResult, Status
from concretize.strips.pddl_io import parse_domain, parse_problem

from conftest import ipc
from helpers import check_candidate, keys, traces_for

# Small cases of known candidates (tests/test_learning.py has more): one trace, then two.
CASES = [
    ("printer.pddl", {"cool"}, ["printer-1.pddl"], {}),
    ("keys.pddl", {"has"}, ["keys-3.pddl"], {"init_facts": 1, "max_arity": 1}),
    ("printer.pddl", {"cool"}, ["printer-2.pddl", "printer-3.pddl"], {"init_facts": 2}),
    ("keys.pddl", {"has"}, ["keys-2.pddl", "keys-3.pddl"], {"init_facts": 1, "max_arity": 1}),
]


def option(command: str, flag: str):
    """The argparse action of `concretize COMMAND`'s option `flag`."""
    parser = build_parser()._subparsers._group_actions[0].choices[command]
    [found] = [a for a in parser._actions if flag in a.option_strings]
    return found


@pytest.mark.parametrize("name", list(METHODS))
@pytest.mark.parametrize("domain,removed,problems,settings", CASES)
def test_every_registered_method_finds_bf_s_models(name, domain, removed, problems, settings):
    # BF judges every canonical model (checked against an independent enumeration in test_learning): a method
    # testing every trace at once finds exactly its models and weights; one testing a trace at a time finds them
    # on a single trace, and beyond it candidates that pass every trace they do not name as failed.
    incomplete, traces = traces_for(domain, removed, problems)
    bf = learn(incomplete, traces, LearnSettings(method="bf", **settings))
    found = learn(incomplete, traces, LearnSettings(method=name, **settings))
    method = search_method(name)
    assert bf.complete and found.complete and bf.candidates
    assert found.stats.method == name and found.stats.models_searched > 0
    if not method.online or len(traces) == 1:
        assert keys(found) == keys(bf)
        weights = {c.model.key: c.weight for c in bf.candidates}
        assert all(c.weight == pytest.approx(weights[c.model.key]) for c in found.candidates)
    else:
        assert found.candidates
    for c in found.candidates:
        check_candidate(c.model, c.init_facts, [t for t in traces if t.name not in c.failed_traces], [BuiltinPlanner()])


def test_a_method_is_used_from_its_registry_line(monkeypatch, request):
    # A method of a test's own (SS under another name), found by its line: settings, learn, stats, --method.
    module = ModuleType("concretize.learning.methods.probe")
    module.METHOD = SearchMethod(name="probe", display="Probe", search=sample_based)
    monkeypatch.setitem(sys.modules, module.__name__, module)
    monkeypatch.setitem(METHODS, "probe", ("probe", "a test's search"))
    request.addfinalizer(search_method.cache_clear)  # the probe is no method of the other tests
    incomplete, traces = traces_for(*CASES[2][:3])
    ss = learn(incomplete, traces, LearnSettings(method="ss", **CASES[2][3]))
    probe = learn(incomplete, traces, LearnSettings(method="probe", **CASES[2][3]))
    assert keys(probe) == keys(ss) and probe.stats.method == "probe"
    assert probe.stats.to_json(probe.settings)["models_searched"] == ss.stats.models_searched
    action = option("learn", "--method")
    assert "probe" in action.choices and action.help.endswith(" or a test's search")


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
    action = option("learn", "--planner")
    assert "halving" in action.choices and "a test's planner (halving)" in action.help
    with pytest.raises(InputError, match=r"unknown planner 'nope'.*halving"):
        make_planner("nope")


class GroundBlind:
    """A planner of a test's own that reads ground tasks and is no builtin A*: blind A* on `instance.search`."""

    name = "ground-blind"
    reads_ground_tasks = True

    def __init__(self) -> None:
        self.calls = self.expanded = 0

    def solve(self, instance: Instance, bound: int | None = None, budget: Budget = UNLIMITED) -> Outcome:
        self.calls += 1
        result = astar(instance.search, bound=bound, heuristic="blind")
        self.expanded += result.expanded
        if result.plan is None:
            return Outcome(Status.NONE, None, self.name, result.expanded)
        steps = tuple((instance.task.actions[i].operator, instance.task.actions[i].args) for i in result.plan)
        return Outcome(Status.PLAN, PlanResult(steps, result.cost or 0), self.name, result.expanded)

    def close(self) -> None:
        pass


def test_a_planner_that_reads_ground_tasks_answers_c3_by_its_solve(monkeypatch):
    # C3 ran the builtin A* itself for any planner reading ground tasks and then asked it for the builtin's
    # share and refuter: a registered planner of that kind stopped `learn` with an AttributeError.
    from concretize.evaluation.configs import configuration, instances
    from concretize.traces.teacher import teacher_traces

    monkeypatch.setitem(PLANNERS, "ground-blind", (f"{__name__}:GroundBlind", "a test's planner (ground-blind)"))
    config = configuration("rovers-img")  # C3 searches the model and M~ (the split bound) here
    planner = BuiltinPlanner()
    incomplete, traces = teacher_traces(config.complete, frozenset(config.removed),
                                        instances(config, planner).traces, planner)  # fmt: skip
    builtin = learn(incomplete, traces, config.settings("ss"))
    blind = learn(incomplete, traces, replace(config.settings("ss"), planner="ground-blind"))
    assert blind.complete and blind.candidates and keys(blind) == keys(builtin)
    c3 = blind.stats.to_json(blind.settings)["c3"]
    assert c3["searches"] > 0 and c3["m_tilde_searches"] > 0
