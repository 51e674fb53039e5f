"""Options shared by several commands."""

from __future__ import annotations

import argparse

from concretize.planning import PLANNERS


def planner_option(parser: argparse.ArgumentParser, what: str = "optimal planner") -> None:
    """`--planner builtin|fd`: `what` it plans."""
    parser.add_argument(
        "--planner",
        choices=PLANNERS,
        default=PLANNERS[0],
        help=f"{what}: the in-process A* (builtin, default) or Fast Downward (fd)",
    )
