"""Options shared by several commands."""

from __future__ import annotations

import argparse
import math

from concretize.planning import PLANNERS


def planner_option(parser: argparse.ArgumentParser, what: str = "optimal planner") -> None:
    """`--planner builtin|fd|symk|auto`: `what` it plans."""
    parser.add_argument(
        "--planner",
        choices=PLANNERS,
        default=PLANNERS[0],
        help=f"{what}: the in-process A* (builtin, default), Fast Downward's A* (fd), SymK's symbolic search "
        "(symk), or auto: the in-process A* for a few hundred expansions, then SymK",
    )


def finite_float(text: str) -> float:
    """An argparse type: a finite number (`nan` and `inf` are refused, as JSON cannot hold them)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got '{text}'") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a finite number, got '{text}'")
    return value


def force_option(parser: argparse.ArgumentParser, what: str = "--out") -> None:
    """`--force`: replace an earlier result of concretize in the output directory (never anything else)."""
    parser.add_argument(
        "--force",
        action="store_true",
        help=f"replace an earlier result of concretize in {what} (a directory holding anything else is never replaced)",
    )
