"""The registry of benchmark domains (issue 24): one module per domain, read by the harness, the report and the CLI."""

from __future__ import annotations

from pathlib import Path

import pytest

from concretize.evaluation import configs, generators, records, report
from concretize.evaluation.domains import FOREIGN_NAMES, NAMES, PAPER_NAMES, benchmark_domain, benchmark_domains
from concretize.evaluation.domains.base import BenchmarkDomain, Configuration

DOMAINS = Path(configs.__file__).parent / "domains"


def test_every_domain_module_is_registered_once():
    modules = {p.stem for p in DOMAINS.glob("*.py")} - {"__init__", "base"}
    assert sorted(n.replace("-", "_") for n in NAMES) == sorted(modules)
    assert len(set(NAMES)) == len(NAMES)


@pytest.mark.parametrize("name", NAMES)
def test_a_module_defines_the_domain_it_is_registered_as(name):
    domain = benchmark_domain(name)
    assert domain.name == name and domain.display and domain.origin in ("IPC", "PDDLGym", "paper")
    assert domain.configurations, f"{name} has no configuration"
    assert generators.complete_domain(name) is generators.complete_domain(name)  # read once
    assert generators.kinds(name) == domain.kinds


def test_the_harness_reads_the_registry():
    assert tuple(c for d in benchmark_domains(PAPER_NAMES) for c in d.configurations) == configs.CONFIGS
    assert tuple(c for d in benchmark_domains(FOREIGN_NAMES) for c in d.configurations) == configs.FOREIGN
    assert generators.BENCHMARKS == PAPER_NAMES == ("rovers", "gold-miner", "packing")
    assert list(report.DOMAIN_NAMES) == list(NAMES) and report.DOMAIN_NAMES["gold-miner"] == "Miner"
    assert records.KNOWN_DOMAINS == NAMES


def test_an_unknown_benchmark_is_an_error_naming_the_known_ones():
    with pytest.raises(ValueError, match="unknown benchmark 'chess' \\(choose one of: rovers, gold-miner, packing, "):
        benchmark_domain("chess")


def _domain(*configurations: Configuration) -> BenchmarkDomain:
    return BenchmarkDomain(
        name="toy", origin="paper", display="Toy", load=lambda: None, generate=lambda rng, name, kind: None,
        kinds=("a", "b"), max_cost=5, configurations=configurations,
    )  # fmt: skip


def test_a_domain_checks_its_configurations_when_built():
    _domain(Configuration("toy-p", "toy", ("p",), 1, 2, 3, trace_kinds=("a",), test_kinds=("b",)))
    with pytest.raises(ValueError, match="configuration toy-q is of rovers, listed under toy"):
        _domain(Configuration("toy-q", "rovers", ("q",), 1, 2, 3))
    with pytest.raises(ValueError, match="configuration toy-r: unknown toy problem kind\\(s\\) c"):
        _domain(Configuration("toy-r", "toy", ("r",), 1, 2, 3, trace_kinds=("a", "c")))
