"""The demo tells the packing story end to end."""

from __future__ import annotations

from concretize.cli import main
from concretize.evaluation.packing_demo import run_demo


def test_demo_default_plan_fails_and_learning_finds_not_fragile():
    lines: list[str] = []
    assert run_demo(out=lines.append) == 0
    text = "\n".join(lines)
    assert "goal NOT reached" in text  # the plan optimal in M~ fails in M*
    assert "unmet precondition: (not_fragile" in text
    assert "<- the true not_fragile, up to renaming" in text


def test_demo_command_exits_zero(capsys):
    assert main(["demo"]) == 0
    assert "candidate models" in capsys.readouterr().out
