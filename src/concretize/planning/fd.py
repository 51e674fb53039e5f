"""Fast Downward as a planner backend: translator in-process, `downward` as a subprocess.

The translator (`fast-downward-translate`) runs inside this process, which avoids
the driver script's start-up cost; the search binary comes from the
`up-fast-downward` wheel and is found without importing that package (whose
`__init__` pulls in unified-planning). Bounded search uses `bound=B`: FD then only
returns plans cheaper than B and exits with code 13 when it proves there are none.
A search may be given a time limit (the subprocess is killed when it passes) and a
memory limit (its address space, so that Fast Downward stops with "out of memory");
either raises `PlannerLimit`.
"""

from __future__ import annotations

import contextlib
import importlib.util
import io
import os
import re
import resource
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

from concretize.errors import PlannerError
from concretize.strips.model import Domain, Problem
from concretize.strips.pddl_io import domain_to_pddl, problem_to_pddl
from concretize.strips.plans import Step

EXIT_SUCCESS = 0
EXIT_SEARCH_UNSOLVABLE = 11
EXIT_SEARCH_UNSOLVED_INCOMPLETE = 12
EXIT_BOUND_UNSOLVABLE = 13
EXIT_OUT_OF_MEMORY = 22
EXIT_UNSUPPORTED = 34


class PlannerLimit(PlannerError):
    """Fast Downward stopped at the time or memory limit it was given (`reason` says which)."""

    def __init__(self, reason: str) -> None:
        super().__init__(f"Fast Downward stopped: {reason}")
        self.reason = reason


def downward_binary() -> Path:
    """Path of the `downward` search binary shipped in the up-fast-downward wheel."""
    spec = importlib.util.find_spec("up_fast_downward")
    if spec is None or not spec.submodule_search_locations:
        raise PlannerError("Fast Downward is not installed (pip install up-fast-downward)")
    base = Path(next(iter(spec.submodule_search_locations)))
    binary = base / "downward" / "builds" / "release" / "bin" / "downward"
    if not binary.exists():
        raise PlannerError(f"Fast Downward's search binary is missing at {binary}")
    return binary


@dataclass
class FDResult:
    steps: tuple[Step, ...] | None
    cost: int | None
    search: str
    expanded: int = 0  # states the search expanded (its "Expanded N state(s)" line)


def translate(domain_file: Path, problem_file: Path, sas_file: Path) -> None:
    """Run FD's translator in-process, writing `sas_file`.

    A task the translator proves unsolvable becomes a trivial task with an
    unreachable goal, which the search then reports as unsolvable.
    """
    from fast_downward.translate import main as translate_main
    from fast_downward.translate import normalize, options, pddl_parser

    options.set_options([str(domain_file), str(problem_file), "--sas-file", str(sas_file)])
    with contextlib.redirect_stdout(io.StringIO()):
        task = pddl_parser.open(domain_filename=str(domain_file), problem_filename=str(problem_file))
        normalize.normalize(task)
        sas_task = translate_main.pddl_to_sas(task)
        with open(sas_file, "w") as out:
            sas_task.output(out)


class FastDownward:
    """Optimal planning with Fast Downward's A* + LM-cut (blind when LM-cut is unsupported)."""

    name = "fd"

    def __init__(self, workdir: str | None = None) -> None:
        self.binary = downward_binary()
        self._tmp = tempfile.TemporaryDirectory(prefix="concretize-fd-", dir=workdir)
        self.dir = Path(self._tmp.name)
        self.calls = 0

    def solve_text(
        self,
        domain_text: str,
        problem_text: str,
        bound: int | None = None,
        time_limit: float | None = None,
        memory_limit_mib: int | None = None,
    ) -> FDResult:
        """Translate and search; `time_limit` (seconds) and `memory_limit_mib` bound the search process."""
        self.calls += 1
        dom = self.dir / "domain.pddl"
        prob = self.dir / "problem.pddl"
        sas = self.dir / "output.sas"
        plan_file = self.dir / "plan"
        dom.write_text(domain_text)
        prob.write_text(problem_text)
        with contextlib.suppress(FileNotFoundError):
            plan_file.unlink()
        try:
            translate(dom, prob, sas)
        except SystemExit as exc:
            raise PlannerError(f"Fast Downward's translator stopped (exit {exc.code})") from None
        except Exception as exc:  # the translator's own errors, e.g. on exotic input
            raise PlannerError(f"Fast Downward's translator failed: {exc}") from None
        for heuristic in ("lmcut()", "blind()"):
            bound_arg = f", bound={bound}" if bound is not None else ""
            search = f"astar({heuristic}{bound_arg})"
            with open(sas) as stdin:
                try:
                    proc = subprocess.run(
                        [str(self.binary), "--search", search, "--internal-plan-file", str(plan_file)],
                        stdin=stdin,
                        capture_output=True,
                        text=True,
                        cwd=self.dir,
                        env={**os.environ, "LC_ALL": "C"},
                        timeout=time_limit,
                        preexec_fn=_address_space_limit(memory_limit_mib),
                    )
                except subprocess.TimeoutExpired:
                    raise PlannerLimit(f"time limit of {time_limit:.1f} s") from None
            code = proc.returncode
            if memory_limit_mib is not None and (
                code == EXIT_OUT_OF_MEMORY or "error while loading shared libraries" in proc.stderr
            ):
                raise PlannerLimit(f"memory limit of {memory_limit_mib} MiB")
            if code == EXIT_UNSUPPORTED and heuristic == "lmcut()":
                continue  # e.g. conditional effects from an add-delete pair
            if code == EXIT_SUCCESS:
                return _read_plan(plan_file, search, _expanded(proc.stdout))
            if code in (EXIT_SEARCH_UNSOLVABLE, EXIT_BOUND_UNSOLVABLE, EXIT_SEARCH_UNSOLVED_INCOMPLETE):
                return FDResult(None, None, search, _expanded(proc.stdout))
            tail = (proc.stdout + proc.stderr).strip().splitlines()[-3:]
            raise PlannerError(f"Fast Downward's search failed with exit code {code}: {' | '.join(tail)}")
        raise PlannerError("Fast Downward supports neither LM-cut nor blind search on this task")

    def solve(
        self,
        domain: Domain,
        problem: Problem,
        bound: int | None = None,
        time_limit: float | None = None,
        memory_limit_mib: int | None = None,
    ) -> FDResult:
        """An optimal plan (or, with `bound`, an optimal one among those cheaper than it)."""
        return self.solve_text(
            domain_to_pddl(domain), problem_to_pddl(problem, domain), bound, time_limit, memory_limit_mib
        )

    def close(self) -> None:
        self._tmp.cleanup()


def _address_space_limit(mib: int | None):
    """A `preexec_fn` capping the child's address space at `mib` MiB (None: no limit)."""
    if mib is None:
        return None
    limit = mib * 1024 * 1024

    def apply() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))

    return apply


def _expanded(output: str) -> int:
    """The last "Expanded N state(s)" count of a search's output (0 if none)."""
    found = re.findall(r"Expanded (\d+) state", output)
    return int(found[-1]) if found else 0


def _read_plan(path: Path, search: str, expanded: int = 0) -> FDResult:
    steps: list[Step] = []
    cost = None
    for line in path.read_text().splitlines():
        line = line.strip()
        if line.startswith(";"):
            if "cost =" in line:
                cost = int(line.split("cost =")[1].split()[0])
            continue
        if line:
            parts = line.strip("()").split()
            steps.append((parts[0].lower(), tuple(p.lower() for p in parts[1:])))
    return FDResult(tuple(steps), cost, search, expanded)
