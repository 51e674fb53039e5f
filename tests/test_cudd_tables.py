"""SymK's binary with CUDD's start tables sized (planning/cudd_tables.py): the copy starts CUDD with the
tables asked for, answers as the wheel's binary does in a fraction of its memory, runs the restarts of Gamer's
variable ordering asked for (the best of its first runs: SymK's own order where those hold it), and a binary
that is not the code the patch knows gets no copy (the engine then runs the wheel's own)."""

from __future__ import annotations

import re
import subprocess

import pytest

from concretize.planning import fd as engines
from concretize.planning.backends import EnginePlanner, Instance
from concretize.planning.cudd_tables import sized_binary
from concretize.planning.fd import problem_text
from concretize.planning.outcome import Budget, Status
from concretize.strips.pddl_io import domain_to_pddl, parse_domain, parse_problem

from conftest import ipc


@pytest.fixture(scope="module")
def rovers_p03() -> Instance:
    domain = parse_domain(ipc("rovers"))
    return Instance(domain, parse_problem(ipc("rovers", "p03.pddl"), domain))


def _run(engine: engines.SymK, instance: Instance, search: str) -> subprocess.CompletedProcess:
    """The engine's binary on the instance's translated task, its log captured."""
    sas = engine._translated(domain_to_pddl(instance.domain), problem_text(instance.problem, instance.domain))
    with open(sas) as stdin:
        return subprocess.run(
            [str(engine.binary), "--search", search, "--internal-plan-file", str(engine.dir / "check.plan")],
            stdin=stdin, capture_output=True, text=True, cwd=engine.dir, check=False,
        )  # fmt: skip


def test_symk_runs_a_copy_that_starts_cudd_with_the_tables_asked_for(rovers_p03):
    engine = engines.SymK()
    try:
        assert engine.cudd_nodes == engines.CUDD_NODES and engine.binary != engines.symk_binary()
        done = _run(engine, rovers_p03, "sym_bd(bound=12,silent=true)")
        assert done.returncode == engines.EXIT_SUCCESS
        assert f"CUDD Init: nodes={engines.CUDD_NODES} cache={engines.CUDD_NODES} " in done.stdout
        assert _peak_mib(done.stdout) < 64  # README: "SymK's BDD tables start at about 40 MiB"
    finally:
        engine.close()
    own = engines.SymK(cudd_nodes=None)
    try:
        assert own.binary == engines.symk_binary() and own.cudd_nodes is None
        done = _run(own, rovers_p03, "sym_bd(bound=12)")
        assert "CUDD Init: nodes=16000000 cache=16000000 " in done.stdout and _peak_mib(done.stdout) > 400
    finally:
        own.close()


def _order(log: str) -> list[int]:
    """The variable order a search's log reports ("Sym variable order: ...")."""
    return [int(v) for v in re.findall(r"Sym variable order: ([\d ]+)", log)[-1].split()]


def test_the_copy_runs_the_orderings_restarts_asked_for_and_answers_the_same(tmp_path):
    domain = parse_domain(ipc("rovers"))
    instance = Instance(domain, parse_problem(ipc("rovers", "p04.pddl"), domain))  # 13 variables
    own = engines.SymK(cudd_nodes=None)
    try:
        assert own.restarts == 20
        orders = {"own": _order(_run(own, instance, "sym_bd(bound=9)").stdout)}
        for restarts in (1, 10, 20):
            engine = engines.SymK(cudd_nodes=engines.CUDD_NODES, restarts=restarts)
            try:
                assert engine.restarts == restarts and engine.binary.name.endswith(f"-{restarts}")
                done = _run(engine, instance, "sym_bd(bound=9)")
                assert done.returncode == engines.EXIT_SUCCESS  # its optimum is 8 (below: the same answers)
                orders[restarts] = _order(done.stdout)
                planner = EnginePlanner(engine)
                assert planner.solve(instance, bound=8).status is Status.NONE
                assert planner.solve(instance, bound=9).answer().cost == 8
            finally:
                engine.close()
    finally:
        own.close()
    assert sorted(orders["own"]) == list(range(13))
    # seeded alike, the copy's first runs are SymK's: 1 restart misses SymK's order here, 10 find it
    assert orders[1] != orders["own"] and orders[10] == orders[20] == orders["own"]
    default = engines.SymK()
    try:
        assert default.restarts == engines.GAMER_RESTARTS and default.cudd_nodes == engines.CUDD_NODES
    finally:
        default.close()


@pytest.mark.parametrize("restarts", [0, -1, 21])
def test_ordering_restarts_out_of_range_are_refused(tmp_path, restarts):
    with pytest.raises(ValueError, match="Gamer's ordering runs 1 to 20 restarts"):
        sized_binary(engines.symk_binary(), 1000, tmp_path, restarts)


def _peak_mib(log: str) -> float:
    """The peak memory a search reports at its end ("Peak memory: N KB"), in MiB."""
    return int(re.findall(r"Peak memory: (\d+) KB", log)[-1]) / 1024


def test_the_copy_answers_as_symk_does_within_a_memory_limit_symks_own_tables_exceed(rovers_p03):
    budget = Budget(memory_mib=200)
    own = EnginePlanner(engines.SymK(cudd_nodes=None))
    sized = EnginePlanner(engines.SymK())
    try:
        assert own.solve(rovers_p03, bound=11, budget=budget).status is Status.MEMORY
        assert sized.solve(rovers_p03, bound=11, budget=budget).status is Status.NONE
        assert sized.solve(rovers_p03, bound=12, budget=budget).answer().cost == 11
        assert own.solve(rovers_p03, bound=12).answer().cost == 11
    finally:
        own.close()
        sized.close()


@pytest.mark.parametrize("nodes", [64, 5_000])
def test_tables_too_small_for_the_search_grow_and_give_the_same_answers(rovers_p03, nodes):
    engine = EnginePlanner(engines.SymK(cudd_nodes=nodes))
    try:
        assert engine._engine.cudd_nodes == nodes
        assert engine.solve(rovers_p03, bound=11).status is Status.NONE
        assert engine.solve(rovers_p03).answer().cost == 11
    finally:
        engine.close()


def test_a_binary_that_is_not_symks_gets_no_copy(tmp_path, monkeypatch):
    script = tmp_path / "script"
    script.write_text("#!/bin/sh\nexit 12\n")
    assert sized_binary(script, 1000, tmp_path) is None  # not ELF
    assert sized_binary(engines.downward_binary(), 1000, tmp_path) is None  # Fast Downward: no SymVariables
    copy = sized_binary(engines.symk_binary(), 1000, tmp_path)
    assert copy is not None and copy.stat().st_size < engines.symk_binary().stat().st_size // 10
    assert sized_binary(copy, 2000, tmp_path) is None  # a copy has no symbol table left to find the code by
    monkeypatch.setattr(engines, "symk_binary", engines.downward_binary)
    engine = engines.SymK()
    try:
        assert engine.binary == engines.downward_binary() and engine.cudd_nodes is None  # the binary as it is
    finally:
        engine.close()


@pytest.mark.parametrize("nodes", [0, -1, 2**31])
def test_table_sizes_out_of_range_are_refused(tmp_path, nodes):
    with pytest.raises(ValueError, match="CUDD's start tables"):
        sized_binary(engines.symk_binary(), nodes, tmp_path)


@pytest.mark.parametrize("kind", ["symk", "race"])
def test_a_search_past_its_cpu_seconds_with_small_tables_starts_again_with_symks_own(
    tmp_path, rovers_p03, monkeypatch, kind
):
    monkeypatch.setattr(engines, "SMALL_TABLES_SECONDS", 0.05)
    busy = tmp_path / "busy"
    busy.write_text("#!/bin/sh\nwhile :; do :; done\n")  # a search with small tables that never ends
    busy.chmod(0o755)
    engine = engines.SymK() if kind == "symk" else engines.Race(runners=())  # SymK alone: A* would prove first
    engine.binary = busy
    try:
        assert not engine.grown
        assert engine.solve(rovers_p03.domain, rovers_p03.problem, 11).status is Status.NONE  # SymK's own proof
        assert engine.grown  # and every later search starts with SymK's own tables at once
        assert engine.solve(rovers_p03.domain, rovers_p03.problem, 12).cost == 11
    finally:
        engine.close()
