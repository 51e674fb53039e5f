"""Fast Downward and SymK as planner backends: translator in-process, the search binary as a subprocess.

The translator (`fast-downward-translate`) runs inside this process, which avoids
the driver script's start-up cost; the search binaries come from the wheels
`up-fast-downward` (A* with LM-cut) and `up-symk` (symbolic bidirectional uniform-cost
search, SymK being a fork of Fast Downward that reads the same translated task), each
found without importing its package (whose `__init__` pulls in unified-planning).
Bounded search uses `bound=B` in both: they only return plans cheaper than B.

Each exit code the project relies on is mapped explicitly to a `Status` (the codes are
those of each wheel's `driver/returncodes.py`); any other code is an error. A search
is given the budget's time (the subprocess is killed when it passes) and memory (its
address space, so that the engine stops with "out of memory"); a stop is reported as
such, never as "no plan".

`Race` answers C3's question "a plan cheaper than B?" with three searches at once on the same
translated task: SymK's `sym_bd(bound=B)`, which proves or finds; Fast Downward's greedy
best-first search with FF and the bound, which often finds a cheaper plan in a fraction of a
second where a proof of optimality takes minutes (its plan is cheaper than B, not optimal; its
exhaustion proves nothing, since it never reopens a state reached again more cheaply); and Fast
Downward's `astar(lmcut(), bound=B)`, which finds a cheaper plan in a few states where the
greedy search is misled (and whose exhaustion is a proof: A* with an admissible heuristic and a
bound on the real cost is complete below it). The two Fast Downward searches are `Runner`s: each
with a small CPU budget, an address space and a lower priority than SymK.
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
import time
from collections import Counter
from dataclasses import dataclass, replace
from pathlib import Path
from typing import IO, ClassVar

from concretize.errors import PlannerError
from concretize.outputs import remove_scratch, write_scratch
from concretize.planning.cudd_tables import SYMK_NODES, SYMK_RESTARTS, sized_binary
from concretize.planning.outcome import UNLIMITED, Budget, PlannerLimit, PlanResult, Status
from concretize.strips.model import Domain, Problem
from concretize.strips.pddl_io import domain_to_pddl, problem_to_pddl
from concretize.strips.plans import Step

__all__ = ["PlannerLimit"]

# driver/returncodes.py of both wheels (SymK's lacks 13: its bounded search ends with 12)
EXIT_SUCCESS = 0
EXIT_SEARCH_UNSOLVABLE = 11
EXIT_SEARCH_UNSOLVED_INCOMPLETE = 12
EXIT_SEARCH_UNSOLVABLE_WITHIN_BOUND = 13  # Fast Downward only
EXIT_SEARCH_OUT_OF_MEMORY = 22
EXIT_SEARCH_OUT_OF_TIME = 23
EXIT_SEARCH_OUT_OF_MEMORY_AND_TIME = 24
EXIT_SEARCH_UNSUPPORTED = 34

# Fast Downward's A*: complete, so it ends with 11 (unsolvable) or, when the bound pruned, 13.
FD_CODES = {
    EXIT_SUCCESS: Status.PLAN,
    EXIT_SEARCH_UNSOLVABLE: Status.NONE,
    EXIT_SEARCH_UNSOLVABLE_WITHIN_BOUND: Status.NONE,
    EXIT_SEARCH_OUT_OF_MEMORY: Status.MEMORY,
    EXIT_SEARCH_OUT_OF_TIME: Status.TIME,
    EXIT_SEARCH_OUT_OF_MEMORY_AND_TIME: Status.MEMORY,
    EXIT_SEARCH_UNSUPPORTED: Status.UNSUPPORTED,
}
# SymK's sym_bd: it ends with 12 when its frontiers pass the bound without a plan ("Search
# stopped without finding a solution"), and with 11 when they close below it. We never give
# it `max_time` (the one option that makes it stop early with 12), so 12 is a proof.
SYMK_CODES = {
    EXIT_SUCCESS: Status.PLAN,
    EXIT_SEARCH_UNSOLVABLE: Status.NONE,
    EXIT_SEARCH_UNSOLVED_INCOMPLETE: Status.NONE,
    EXIT_SEARCH_OUT_OF_MEMORY: Status.MEMORY,
    EXIT_SEARCH_OUT_OF_TIME: Status.TIME,
    EXIT_SEARCH_OUT_OF_MEMORY_AND_TIME: Status.MEMORY,
    EXIT_SEARCH_UNSUPPORTED: Status.UNSUPPORTED,
}
# Fast Downward's bounded greedy search in a race: only a plan is an answer; every other end of it
# (its bounded space exhausted without reopening, a limit, an unsupported heuristic) leaves the call to SymK.
GREEDY_CODES = {
    EXIT_SUCCESS: Status.PLAN,
    EXIT_SEARCH_UNSOLVABLE: Status.UNSUPPORTED,
    EXIT_SEARCH_UNSOLVED_INCOMPLETE: Status.UNSUPPORTED,
    EXIT_SEARCH_UNSOLVABLE_WITHIN_BOUND: Status.UNSUPPORTED,
    EXIT_SEARCH_OUT_OF_MEMORY: Status.UNSUPPORTED,
    EXIT_SEARCH_OUT_OF_TIME: Status.UNSUPPORTED,
    EXIT_SEARCH_OUT_OF_MEMORY_AND_TIME: Status.UNSUPPORTED,
    EXIT_SEARCH_UNSUPPORTED: Status.UNSUPPORTED,
}
# Fast Downward's bounded A* with LM-cut in a race: a plan, or a proof when its bounded space is exhausted
# (11, 13: A* is complete below the bound); a limit or an unsupported heuristic (conditional effects) leaves
# the call to SymK, and so does 12, which a complete search does not end with.
ASTAR_CODES = {
    **GREEDY_CODES,
    EXIT_SEARCH_UNSOLVABLE: Status.NONE,
    EXIT_SEARCH_UNSOLVABLE_WITHIN_BOUND: Status.NONE,
}


@dataclass(frozen=True)
class Runner:
    """A Fast Downward search run beside SymK in a race: its search (`{bound}` filled in), what its exit codes
    mean (NONE only where its end is a proof), the CPU seconds after which it is killed, its address space."""

    name: str
    title: str
    search: str
    codes: dict[int, Status]
    cpu_seconds: float
    mib: int


# 0.5 s of its CPU: it finds its plans at once or, as measured, not soon; 256 MiB: it must not crowd out SymK
GREEDY = Runner("greedy", "Fast Downward's greedy search", "eager_greedy([ff()], bound={bound})", GREEDY_CODES,
                0.5, 256)  # fmt: skip
# 0.3 s of its CPU: its wins measured took 0.06-0.16 s (Satellite 9's split-bound search below 26, which SymK
# did not answer in 45 s; Satellite 5's first hand-over), and on proofs, which SymK wins, 1 s slowed the race
ASTAR = Runner("astar", "Fast Downward's A*", "astar(lmcut(), bound={bound})", ASTAR_CODES, 0.3, 512)
RUNNERS = (GREEDY, ASTAR)  # what runs beside SymK in a race (docs/benchmarks.md)
RUNNER_WALL_SECONDS = 5.0  # a runner's wall time at most (at nice 10 on a loaded machine, its CPU budget comes slowly)
RUNNER_NICE = 10  # the runners' lower priority: on a loaded machine SymK's proof comes first ...
# ... once a runner has used this much CPU; until then it runs at SymK's priority: the runners' wins took 0.006-0.04 s
# of their CPU, but at nice 10 beside SymK up to 0.45 s of wall time (satellite-5's A*, -6's and -7's greedy search)
RUNNER_EAGER_SECONDS = 0.05
# When a proof is expected (the question's last answer was one: `Race.expect_proof`), the runners start only
# once SymK has used this much CPU: SymK's proofs of Gripper and Satellite 5-6 took 0.14-0.45 s of it, and ran
# 15-45% longer in the race than alone (docs/benchmarks.md)
PROOF_RUNNERS_AFTER = 0.3
POLL_SECONDS = 0.002  # how often a race looks at its searches (whether they ended)
CPU_READ_SECONDS = 0.02  # ... and at most how often it reads their CPU seconds (/proc: most of a poll's cost)
CLOCK_TICKS = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100
TRANSLATED = 8  # translated tasks an engine keeps for reuse
CUDD_NODES = 1_000_000  # SymK's CUDD tables at start (SymK's own: 16 million; docs/benchmarks.md)
GAMER_RESTARTS = 10  # ... and its variable ordering's restarts (SymK's own: 20; the same order where measured)
SMALL_TABLES_SECONDS = 1.0  # CPU seconds a SymK search runs with those before it starts again with SymK's own


def _wheel_binary(package: str, inner: str, wheel: str) -> Path:
    spec = importlib.util.find_spec(package)
    if spec is None or not spec.submodule_search_locations:
        raise PlannerError(f"{wheel} is not installed (pip install {wheel})")
    binary = Path(next(iter(spec.submodule_search_locations))) / inner / "builds" / "release" / "bin" / "downward"
    if not binary.exists():
        raise PlannerError(f"the search binary of {wheel} is missing at {binary}")
    return binary


def downward_binary() -> Path:
    """Path of the `downward` search binary shipped in the up-fast-downward wheel."""
    return _wheel_binary("up_fast_downward", "downward", "up-fast-downward")


def symk_binary() -> Path:
    """Path of SymK's `downward` search binary shipped in the up-symk wheel."""
    return _wheel_binary("up_symk", "symk", "up-symk")


@dataclass
class EngineResult:
    """One engine call: its status, the plan when found, the search string, the states expanded."""

    status: Status
    steps: tuple[Step, ...] | None
    cost: int | None
    search: str
    expanded: int = 0  # the last "Expanded N state(s)" line (Fast Downward; SymK reports none)
    detail: str = ""
    seconds: float = 0.0

    @property
    def found(self) -> PlanResult | None:
        if self.steps is None:
            return None
        return PlanResult(self.steps, self.cost if self.cost is not None else len(self.steps))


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
        text = io.StringIO()
        sas_task.output(text)
        write_scratch(sas_file, text.getvalue())


def problem_text(problem: Problem, domain: Domain) -> str:
    """The problem as PDDL without the objects that are the domain's constants.

    A problem may list a constant of its domain among its objects (the builtin planner
    reads both as one object); Fast Downward's translator refuses the repeated name.
    """
    constants = {c.name for c in domain.constants}
    if any(o.name in constants for o in problem.objects):
        problem = replace(problem, objects=tuple(o for o in problem.objects if o.name not in constants))
    return problem_to_pddl(problem, domain)


class Engine:
    """A compiled optimal planner: translate, then run its search binary under a budget."""

    name = "engine"
    title = "the engine"
    codes: ClassVar[dict[int, Status]] = {}

    def __init__(self, binary: Path, workdir: str | None = None) -> None:
        self.binary = binary
        self._tmp = tempfile.TemporaryDirectory(prefix=f"concretize-{self.name}-", dir=workdir)
        self.dir = Path(self._tmp.name)
        self.calls = 0
        self.translations = 0
        self._tasks: dict[tuple[str, str], Path] = {}  # the translated tasks, by their PDDL (TRANSLATED at most)

    def searches(self, bound: int | None) -> list[str]:
        """The search strings to try in order (the next one only if the previous is unsupported)."""
        raise NotImplementedError

    def solve(self, domain: Domain, problem: Problem, bound: int | None = None, budget: Budget = UNLIMITED):
        """An optimal plan (or, with `bound`, an optimal one among those cheaper than it)."""
        return self.solve_text(domain_to_pddl(domain), problem_text(problem, domain), bound, budget)

    def solve_text(
        self, domain_text: str, problem_text: str, bound: int | None = None, budget: Budget = UNLIMITED
    ) -> EngineResult:
        """Translate and search within `budget`."""
        self.calls += 1
        start = time.perf_counter()
        sas = self._translated(domain_text, problem_text)
        result = None
        for search in self.searches(bound):
            result = self._search(sas, search, budget)
            if result.status is not Status.UNSUPPORTED:
                break
        assert result is not None
        result.seconds = time.perf_counter() - start
        return result

    def _translated(self, domain_text: str, problem_text: str) -> Path:
        """The task translated, once per (domain, problem): the split bound asks M~ of a trace at several bounds."""
        key = (domain_text, problem_text)
        sas = self._tasks.get(key)
        if sas is None:
            if len(self._tasks) >= TRANSLATED:
                remove_scratch(self._tasks.pop(next(iter(self._tasks))))
            sas = self.dir / f"task{self.translations}.sas"
            self._translate(domain_text, problem_text, sas)
            self.translations += 1
            self._tasks[key] = sas
        return sas

    def _translate(self, domain_text: str, problem_text: str, sas: Path) -> None:
        dom = self.dir / "domain.pddl"
        prob = self.dir / "problem.pddl"
        write_scratch(dom, domain_text)
        write_scratch(prob, problem_text)
        try:
            translate(dom, prob, sas)
        except SystemExit as exc:
            raise PlannerError(f"Fast Downward's translator stopped (exit {exc.code})") from None
        except Exception as exc:  # the translator's own errors, e.g. on exotic input
            raise PlannerError(f"Fast Downward's translator failed: {exc}") from None

    def _search(self, sas: Path, search: str, budget: Budget) -> EngineResult:
        run = _Run.start(self.binary, sas, search, self.dir, "search", budget.memory_mib)
        time_limit = budget.seconds_left()
        try:
            run.proc.wait(timeout=time_limit)
        except subprocess.TimeoutExpired:
            run.stop()
            return EngineResult(Status.TIME, None, None, search, detail=f"time limit of {time_limit:.1f} s")
        return run.result(self.codes, self.title, budget.memory_mib)

    def close(self) -> None:
        self._tmp.cleanup()


class FastDownward(Engine):
    """Optimal planning with Fast Downward's A* + LM-cut (blind when LM-cut is unsupported)."""

    name = "fd"
    title = "Fast Downward"
    codes = FD_CODES

    def __init__(self, workdir: str | None = None) -> None:
        super().__init__(downward_binary(), workdir)

    def searches(self, bound: int | None) -> list[str]:
        bound_arg = f", bound={bound}" if bound is not None else ""
        return [f"astar({h}{bound_arg})" for h in ("lmcut()", "blind()")]  # blind: e.g. conditional effects


class SymK(Engine):
    """Optimal planning with SymK's symbolic bidirectional uniform-cost search `sym_bd`.

    SymK itself starts CUDD with tables of 16 million entries in every call (about 450 MB
    touched and 0.2-0.4 s, whatever the task) and runs Gamer's variable ordering with 20 restarts
    (0.1-0.25 s on C3's tasks); the engine runs a copy of the binary that starts the tables at
    `cudd_nodes` and runs `restarts` of the ordering's (planning/cudd_tables.py), or the wheel's
    own binary when the copy cannot be made. CUDD grows small tables as a search needs, but its
    cache grows only while it hits, so a long search is slower with them (2.7x on a Rovers 8 proof
    of 13 s): a search still running after SMALL_TABLES_SECONDS of CPU starts again with SymK's own
    binary (its tables and its full ordering), and so does every later search of the engine
    (`grown`). Either binary's answer is the same.
    """

    name = "symk"
    title = "SymK"
    codes = SYMK_CODES

    def __init__(
        self, workdir: str | None = None, cudd_nodes: int | None = CUDD_NODES, restarts: int = GAMER_RESTARTS
    ) -> None:
        super().__init__(symk_binary(), workdir)
        self.own_binary = self.binary
        self.cudd_nodes = None
        self.restarts = SYMK_RESTARTS  # the ordering's restarts of `binary`
        self.grown = False
        if cudd_nodes is not None and (cudd_nodes, restarts) != (SYMK_NODES, SYMK_RESTARTS):
            sized = sized_binary(self.binary, cudd_nodes, self.dir, restarts)
            if sized is not None:
                self.binary, self.cudd_nodes, self.restarts = sized, cudd_nodes, restarts

    def _start(self, sas: Path, search: str, memory: int | None) -> _Run:
        """SymK's search: with the small tables (and their CPU limit) until one search outgrew them."""
        small = self.cudd_nodes is not None and not self.grown
        binary = self.binary if small else self.own_binary
        limit = SMALL_TABLES_SECONDS if small else None
        return _Run.start(binary, sas, search, self.dir, "symk", memory, cpu_limit=limit)

    def _regrow(self, run: _Run, sas: Path, memory: int | None) -> _Run:
        """`run` if it may go on, else (past its CPU limit) the same search started again with SymK's own tables."""
        if run.cpu_limit is None or run.proc.poll() is not None or run.cpu_seconds(CPU_READ_SECONDS) <= run.cpu_limit:
            return run
        run.stop()
        self.grown = True
        return self._start(sas, run.search, memory)

    def _search(self, sas: Path, search: str, budget: Budget) -> EngineResult:
        run = self._start(sas, search, budget.memory_mib)
        time_limit = budget.seconds_left()
        try:
            while run.proc.poll() is None:
                if budget.deadline is not None and time.perf_counter() > budget.deadline:
                    return EngineResult(Status.TIME, None, None, search, detail=f"time limit of {time_limit:.1f} s")
                run = self._regrow(run, sas, budget.memory_mib)
                time.sleep(POLL_SECONDS if run.cpu_limit is not None else 10 * POLL_SECONDS)
        finally:
            if run.proc.poll() is None:
                run.stop()
        return run.result(self.codes, self.title, budget.memory_mib)

    def searches(self, bound: int | None) -> list[str]:
        return ["sym_bd(silent=true)" if bound is None else f"sym_bd(bound={bound},silent=true)"]


class Race(SymK):
    """C3's bounded question on SymK and the `runners` (Fast Downward's bounded greedy search and A*) at once:
    the first answer wins (a plan from any, a proof from SymK or A*), the others are killed; a runner runs at
    SymK's priority for its first RUNNER_EAGER_SECONDS of CPU, then RUNNER_NICE below it, and is killed after
    its CPU budget (or RUNNER_WALL_SECONDS) in any case, so that a long proof has both cores to itself
    after that. With `expect_proof` (the portfolio sets it for a question whose last hand-over was a proof) the
    runners start only once SymK has used PROOF_RUNNERS_AFTER of CPU: a short proof runs alone.

    Which plan refutes a model then depends on which search ends first (all are cheaper than the
    bound); the answer does not. Only for C3's "a plan cheaper than B?": its plans are not optimal.
    """

    name = "race"

    def __init__(self, workdir: str | None = None, runners: tuple[Runner, ...] = RUNNERS) -> None:
        super().__init__(workdir)
        self.runners = runners
        self.binaries = {runner.name: downward_binary() for runner in runners}
        self.wins: Counter[str] = Counter()  # the calls each runner answered before SymK, by its name
        self.expect_proof = False  # the next calls: SymK alone for PROOF_RUNNERS_AFTER of its CPU, then the runners

    def solve_text(
        self, domain_text: str, problem_text: str, bound: int | None = None, budget: Budget = UNLIMITED
    ) -> EngineResult:
        if bound is None:
            raise ValueError("a race answers bounded calls only (its plans are not optimal)")
        self.calls += 1
        start = time.perf_counter()
        sas = self._translated(domain_text, problem_text)
        result = self._race(sas, bound, budget)
        result.seconds = time.perf_counter() - start
        return result

    def _race(self, sas: Path, bound: int, budget: Budget) -> EngineResult:
        memory = budget.memory_mib
        symk: _Run | None = self._start(sas, self.searches(bound)[0], memory)
        helpers: list[tuple[_Run, Runner, int]] = []
        waiting = self.expect_proof  # the runners not started yet
        eager: set[int] = set()  # the runners (by pid) still at SymK's priority

        def start_runners() -> float:
            for runner in self.runners:
                mib = runner.mib if memory is None else min(memory, runner.mib)
                run = _Run.start(self.binaries[runner.name], sas, runner.search.format(bound=bound), self.dir,
                                 runner.name, mib)  # fmt: skip
                helpers.append((run, runner, mib))
                eager.add(run.proc.pid)
            return time.perf_counter() + RUNNER_WALL_SECONDS

        give_up = 0.0 if waiting else start_runners()
        time_limit = budget.seconds_left()
        stopped = None  # SymK's result when it stopped while a runner may still answer
        try:
            while True:
                if waiting and (symk is None or symk.cpu_seconds(CPU_READ_SECONDS) > PROOF_RUNNERS_AFTER):
                    waiting = False
                    give_up = start_runners()
                for helper in list(helpers):
                    run, runner, mib = helper
                    if run.proc.poll() is None:
                        if _tend(run, runner, give_up, eager):
                            helpers.remove(helper)
                        continue
                    helpers.remove(helper)
                    result = run.result(runner.codes, runner.title, mib)
                    if result.status in (Status.PLAN, Status.NONE):
                        self.wins[runner.name] += 1
                        return result
                if symk is not None:
                    symk = self._regrow(symk, sas, memory)
                    if symk.proc.poll() is not None:
                        result = symk.result(self.codes, self.title, memory)
                        symk = None
                        if result.status in (Status.PLAN, Status.NONE):
                            return result
                        stopped = result  # SymK stopped: a runner may still answer
                if symk is None and not helpers and not waiting:
                    assert stopped is not None
                    return stopped
                if budget.deadline is not None and time.perf_counter() > budget.deadline:
                    detail = f"time limit of {time_limit:.1f} s"
                    return EngineResult(Status.TIME, None, None, self.searches(bound)[0], detail=detail)
                time.sleep(POLL_SECONDS)
        finally:
            for run in [run for run, _, _ in helpers] + ([symk] if symk is not None else []):
                run.stop()


def _tend(run: _Run, runner: Runner, give_up: float, eager: set[int]) -> bool:
    """A runner still running: killed (True) past its CPU budget or the wall time `give_up`, else lowered to
    RUNNER_NICE below SymK once past RUNNER_EAGER_SECONDS of CPU (its pid then leaves `eager`)."""
    used = run.cpu_seconds(CPU_READ_SECONDS)
    if used > runner.cpu_seconds or time.perf_counter() > give_up:
        run.stop()  # what it has not found by now it is unlikely to find: the others alone
        return True
    if run.proc.pid in eager and used > RUNNER_EAGER_SECONDS:
        eager.discard(run.proc.pid)
        run.lower_priority(RUNNER_NICE)
    return False


@dataclass
class _Run:
    """One search process of an engine: its binary reading the translated task, its plan file, and its
    output in an anonymous temporary file (read once it has ended)."""

    proc: subprocess.Popen
    search: str
    plan_file: Path
    output: IO[bytes]
    cpu_limit: float | None = None  # CPU seconds after which the engine may start the search again otherwise
    _cpu_read: tuple[float, float] = (float("-inf"), 0.0)  # when its CPU seconds were last read, and what they were

    @classmethod
    def start(
        cls,
        binary: Path,
        sas: Path,
        search: str,
        workdir: Path,
        tag: str,
        memory: int | None,
        cpu_limit: float | None = None,
    ) -> _Run:
        plan_file = workdir / f"{tag}.plan"
        remove_scratch(plan_file)
        output = tempfile.TemporaryFile(dir=workdir)  # noqa: SIM115 (the child writes it; closed by stop or result)
        with open(sas) as stdin:
            proc = subprocess.Popen(
                [str(binary), "--search", search, "--internal-plan-file", str(plan_file)],
                stdin=stdin,
                stdout=output,
                stderr=subprocess.STDOUT,
                cwd=workdir,
                env={**os.environ, "LC_ALL": "C"},
                preexec_fn=_limits(memory),
            )
        return cls(proc, search, plan_file, output, cpu_limit)

    def cpu_seconds(self, max_age: float = 0.0) -> float:
        """The CPU seconds the running search has used (Linux's /proc; elsewhere 0: never past its limit), as read
        at most `max_age` seconds ago (a race's polls read /proc every CPU_READ_SECONDS, not every POLL_SECONDS:
        9% of a core against 3% for three searches, measured)."""
        now = time.perf_counter()
        if now - self._cpu_read[0] < max_age:
            return self._cpu_read[1]
        try:
            with open(f"/proc/{self.proc.pid}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
        except OSError:
            return 0.0
        seconds = (int(fields[11]) + int(fields[12])) / CLOCK_TICKS
        self._cpu_read = (now, seconds)
        return seconds

    def lower_priority(self, nice: int) -> None:
        """Lower the running search's priority by `nice` (at most to 19; nothing if it has ended)."""
        with contextlib.suppress(OSError):  # ended (and not yet reaped) meanwhile
            now = os.getpriority(os.PRIO_PROCESS, self.proc.pid)
            os.setpriority(os.PRIO_PROCESS, self.proc.pid, min(19, now + nice))

    def stop(self) -> None:
        """Kill the search (if it still runs) and reap it."""
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait()
        self.output.close()

    def result(self, codes: dict[int, Status], title: str, memory: int | None) -> EngineResult:
        """The ended search's result by its exit code (`codes`); an unmapped code is an error."""
        code = self.proc.returncode
        self.output.seek(0)
        text = self.output.read().decode(errors="replace")
        self.output.close()
        expanded = _expanded(text)
        if memory is not None and "error while loading shared libraries" in text:
            code = EXIT_SEARCH_OUT_OF_MEMORY  # the address space was too small to even load the binary
        status = codes.get(code)
        if status is None:
            tail = text.strip().splitlines()[-3:]
            raise PlannerError(f"{title}'s search failed with exit code {code}: {' | '.join(tail)}")
        if status is Status.PLAN:
            steps, cost = _read_plan(self.plan_file)
            return EngineResult(status, steps, cost, self.search, expanded)
        detail = ""
        if status is Status.MEMORY:
            detail = f"memory limit of {memory} MiB" if memory is not None else "out of memory"
        elif status is Status.TIME:
            detail = "out of time"
        elif status is Status.UNSUPPORTED:
            detail = text.strip().splitlines()[-1] if text.strip() else ""
        return EngineResult(status, None, None, self.search, expanded, detail)


def _limits(mib: int | None):
    """A `preexec_fn` capping the child's address space at `mib` MiB (None: no limit)."""
    if mib is None:
        return None

    def apply() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (mib * 1024 * 1024, mib * 1024 * 1024))

    return apply


def _expanded(output: str) -> int:
    """The last "Expanded N state(s)" count of a search's output (0 if none)."""
    found = re.findall(r"Expanded (\d+) state", output)
    return int(found[-1]) if found else 0


def _read_plan(path: Path) -> tuple[tuple[Step, ...], int | None]:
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
    return tuple(steps), cost
