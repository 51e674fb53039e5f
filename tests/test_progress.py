"""Progress output of long runs: `Ticker` (solve, traces, suggest) and the search's progress line and
summary (learn): in place on a terminal, one line every few seconds elsewhere, digits grouped."""

from __future__ import annotations

import io
import threading
import time

from concretize.cli.learn import summary_lines
from concretize.cli.progress import ProgressLine, Ticker, progress_text
from concretize.learning.candidates import CandidateSet
from concretize.learning.stats import LearnStats
from concretize.planning.backends import BuiltinPlanner
from concretize.strips.model import Domain
from concretize.strips.pddl_io import parse_domain, parse_problem
from concretize.traces.teacher import teacher_traces

from helpers import DOMAINS


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_a_ticker_says_nothing_for_a_short_step():
    stream = io.StringIO()
    with Ticker(lambda: "solve: searching", stream=stream, interval=60):
        pass
    assert stream.getvalue() == ""


def test_a_ticker_writes_its_status_and_the_time_every_interval_from_a_thread():
    stream = io.StringIO()
    seen = threading.Event()
    status = ["traces: solving 'p1' in M* (1 of 2)"]

    def current() -> str:
        seen.set()
        return status[0]

    with Ticker(current, stream=stream, interval=0.01):
        assert seen.wait(10)  # the thread has written at least one line while the step runs
    lines = stream.getvalue().splitlines()
    assert lines and all(line.startswith("traces: solving 'p1' in M* (1 of 2)  ") for line in lines)
    assert all(line.endswith(" s") for line in lines)


def test_on_a_terminal_a_ticker_rewrites_one_line_and_clears_it():
    stream = Terminal()
    ticker = Ticker(lambda: "suggest: ranking 3 problems", stream=stream)
    assert ticker.interval == 0.5
    ticker.show(ticker.line())
    ticker.show("short")
    ticker.done()
    text = stream.getvalue()
    assert text.startswith("\rsuggest: ranking 3 problems  0.0 s")
    assert "\rshort" in text and "\n" not in text and text.endswith("\r")


def test_the_search_progress_line_groups_digits_and_says_what_bf_tested():
    info = {"models_searched": 47031517, "tested": 1008261, "queue": 0, "cost": 4, "sigma": 2, "c3_calls": 1200}
    assert progress_text({**info, "elapsed": 3.25}) == (
        "models searched 47,031,517 (of them tested 1,008,261)  queue 0  cost 4  sigma 2  C3 1,200  3.2 s"
    )
    stream = io.StringIO()
    line = ProgressLine(stream)
    line({"models_searched": 12345, "queue": 7, "cost": 2})
    line({"models_searched": 99999})  # within 5 s of the last: not written
    assert stream.getvalue() == "models 12,345  queue 7  cost 2  C3 0  0.0 s\n"


def test_bf_summary_says_how_many_it_tested_and_groups_the_model_space():
    stats = LearnStats(method="bf", traces=1, models_searched=47031517, tests=1008261, model_space=61234567)
    rows = summary_lines(CandidateSet(Domain("d"), [], stats))
    assert "  models searched   47,031,517" in rows
    assert "  of them tested    1,008,261 (the others refuted by a failing model they extend)" in rows
    assert "  model space       61,234,567 models within --max-changes and --max-predicates" in rows


def test_traces_are_announced_one_by_one():
    names: list[str] = []


    complete = parse_domain(DOMAINS / "coffee.pddl")
    problems = [(n, parse_problem(DOMAINS / f"{n}.pddl", complete)) for n in ("coffee-1", "coffee-2")]
    teacher_traces(complete, frozenset({"clean"}), problems, BuiltinPlanner(), names.append)
    assert names == ["coffee-1", "coffee-2"]


def test_while_the_search_reports_nothing_the_last_counters_come_again_with_the_time_since():
    stream = io.StringIO()
    line = ProgressLine(stream, interval=0.02)
    line({"models_searched": 3, "queue": 1, "cost": 1, "elapsed": 100.0})
    deadline = time.monotonic() + 10
    while stream.getvalue().count("\n") < 3 and time.monotonic() < deadline:
        time.sleep(0.01)
    line.done()
    lines = stream.getvalue().splitlines()
    assert len(lines) >= 3 and lines[0] == "models 3  queue 1  cost 1  C3 0  100.0 s"
    assert all(x.startswith("models 3  queue 1  cost 1  C3 0  ") for x in lines)
    seconds = [float(x.split()[-2]) for x in lines]
    assert seconds == sorted(seconds)  # one call, several lines: the thread wrote the others
    after = stream.getvalue()
    time.sleep(0.1)
    assert stream.getvalue() == after  # done() stopped the thread


def test_a_ready_line_that_stands_is_shown_again_with_how_long_it_has_stood():
    stream = io.StringIO()
    line = ProgressLine(stream, interval=0.02)
    line({"line": "robust search: expanded 10  open 3"})
    deadline = time.monotonic() + 10
    while stream.getvalue().count("\n") < 2 and time.monotonic() < deadline:
        time.sleep(0.01)
    line.done()
    first, second = stream.getvalue().splitlines()[:2]
    assert first == "robust search: expanded 10  open 3"
    assert second.startswith("robust search: expanded 10  open 3  (the same ") and second.endswith(" s later)")
