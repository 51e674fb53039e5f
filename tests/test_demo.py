"""The demo tells the packing story end to end."""

from __future__ import annotations

import re

from concretize.cli import main
from concretize.demos.packing_demo import run_demo


def test_demo_default_plan_fails_and_learning_finds_not_fragile():
    lines: list[str] = []
    assert run_demo(out=lines.append) == 0
    text = "\n".join(lines)
    assert "goal NOT reached" in text  # the plan optimal in M~ fails in M*
    assert "unmet precondition: (not_fragile" in text
    assert "<- the true not_fragile, up to renaming" in text


def untimed(lines: list[str]) -> list[str]:
    return [re.sub(r"\b\d+\.\d+ s;", "<time> s;", line) for line in lines]


def test_demo_command_prints_the_whole_story(capsys):
    # `concretize demo` prints run_demo's story on stdout (the search time aside) and exits 0;
    # the story ends with the comparison: the default plan (cost 7) reaches the goal in no
    # world and fails in M*, the robust plan (cost 11) in worlds of probability 0.40 and in M*.
    assert main(["demo"]) == 0
    printed = capsys.readouterr().out.splitlines()
    told: list[str] = []
    run_demo(out=told.append)
    assert untimed(printed) == untimed(told)
    rows = {}
    for line in printed:
        m = re.match(r"^  (cost|P\(success\), worlds|in M\* \(GE\)) +(.+?) {2,}(.+)$", line)
        if m:
            rows[m.group(1)] = (m.group(2), m.group(3))
    assert rows == {
        "cost": ("7", "11"),
        "P(success), worlds": ("0.00", "0.40"),
        "in M* (GE)": ("goal NOT reached", "goal reached"),
    }
    assert printed[-2].startswith("Under generous execution a stack that a world forbids is skipped")
