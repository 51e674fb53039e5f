"""The `concretize` command line: the parser, made of the command modules beside this one, and `main`."""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import warnings
from collections.abc import Sequence

from concretize.errors import EXIT_BAD_INPUT, EXIT_OK, ConcretizeError, InputWarning, SettingError
from concretize.version import __version__

# Modules that add subcommands, in the order of `concretize --help`: each defines
# `register(subparsers)`, which adds its parsers with `set_defaults(func=...)`; imports
# inside the handlers keep start-up fast.
COMMAND_MODULES: list[str] = [
    "concretize.cli.demo",
    "concretize.cli.remove",
    "concretize.cli.traces",
    "concretize.cli.solve",
    "concretize.cli.check",
    "concretize.cli.learn",
    "concretize.cli.plan",
    "concretize.cli.run",
    "concretize.cli.evaluate",
    "concretize.cli.compile",
    "concretize.cli.compare",
    "concretize.cli.show",
    "concretize.cli.bench",
    "concretize.cli.report",
    "concretize.cli.suggest",
]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="concretize",
        description="Domain concretization: recover predicates missing from a STRIPS domain "
        "from optimal demonstrations, and plan robustly under what remains unknown.",
    )
    parser.add_argument("--version", action="version", version=f"concretize {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    for module in COMMAND_MODULES:
        importlib.import_module(module).register(sub)
    return parser


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """`concretize: warning: ...` on stderr for an `InputWarning`; Python's form for any other warning."""
    if issubclass(category, InputWarning):
        print(f"concretize: warning: {message}", file=sys.stderr)
    else:
        _python_show_warning(message, category, filename, lineno, file, line)


_python_show_warning = warnings.showwarning


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the `concretize` script: the standard streams guarded (cli/streams.py), the
    termination signals turned into Ctrl-C (cli/signals.py), every error one line."""
    from concretize.cli.streams import guarded, stdout_failure

    with guarded() as (out, _):
        try:
            code = _main(argv)
        except KeyboardInterrupt:  # a signal while the command's outputs were released: it stops at once
            from concretize.cli.signals import interrupted_exit_code

            print("concretize: interrupted", file=sys.stderr)
            return interrupted_exit_code()
        failure = stdout_failure(out)
        if failure is not None:
            print(f"concretize: error: {failure}", file=sys.stderr)
            return EXIT_BAD_INPUT if code == EXIT_OK else code
        return code


def _main(argv: Sequence[str] | None) -> int:
    from concretize.cli.signals import held, interrupted_exit_code, stop_on_signals
    from concretize.outputs import release_all

    warnings.showwarning = _show_warning
    os.environ["MPLBACKEND"] = "agg"  # the pictures are drawn to files: a user's MPLBACKEND (even a bogus one) is moot
    argv = sys.argv[1:] if argv is None else list(argv)
    nul = next((a for a in argv if "\0" in a), None)
    if nul is not None:
        print(f"concretize: error: the argument {nul!r} holds a NUL character, which no file name can", file=sys.stderr)
        return EXIT_BAD_INPUT
    parser = build_parser()
    args = parser.parse_args(argv)
    with stop_on_signals():
        try:
            return int(args.func(args) or 0)
        except ConcretizeError as exc:
            if isinstance(exc, SettingError) and not exc.named:
                exc.as_option()
            print(f"concretize: error: {exc}", file=sys.stderr)
            return exc.exit_code
        except KeyboardInterrupt:
            print("concretize: interrupted", file=sys.stderr)
            return interrupted_exit_code()
        except BrokenPipeError:
            return EXIT_OK
        finally:
            with held():  # a signal now waits until every output is released (its locks, its temporary files)
                release_all()
