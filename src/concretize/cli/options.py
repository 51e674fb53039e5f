"""Options shared by several commands."""

from __future__ import annotations

import argparse
import math

from concretize.planning import PLANNERS


def planner_option(parser: argparse.ArgumentParser, what: str = "optimal planner", default: str = "builtin") -> None:
    """`--planner NAME`, a planner of the registry (planning/__init__.py): `what` it plans, `default` unless told."""
    choices = ", ".join(f"{text}{' (default)' if name == default else ''}" for name, (_, text) in PLANNERS.items())
    parser.add_argument("--planner", choices=PLANNERS, default=default, help=f"{what}: {choices}")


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


def positive_float(text: str) -> float:
    """An argparse type: a finite number above 0 (a time limit)."""
    value = finite_float(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"must be positive, got '{text}'")
    return value


def positive_int(text: str) -> int:
    """An argparse type: a whole number at least 1 (a memory limit in MiB), ASCII digits only."""
    if not text.strip().isascii() or not text.strip().isdigit() or int(text) < 1:
        raise argparse.ArgumentTypeError(f"must be a whole number at least 1, got '{text}'")
    return int(text)


def time_option(parser: argparse.ArgumentParser, what: str) -> None:
    """`--time-limit T` (seconds, above 0): `what` happens when it runs out."""
    parser.add_argument("--time-limit", type=positive_float, default=None, metavar="T", help=what)


def memory_option(parser: argparse.ArgumentParser, what: str) -> None:
    """`--memory-limit MIB` (peak resident memory of the process, at least 1): `what` happens past it."""
    parser.add_argument("--memory-limit", type=positive_int, default=None, metavar="MIB", help=what)
