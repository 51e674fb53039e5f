"""Errors that reach the user as one clear line, never as a traceback, and the command line's exit codes."""

from __future__ import annotations

EXIT_OK = 0
EXIT_NEGATIVE = 1  # the answer is no: no candidate within the bounds, no plan, a plan that fails
EXIT_BAD_INPUT = 2  # an InputError
EXIT_PARTIAL = 3  # a budget stopped the search; the partial result is written
EXIT_PLANNER = 4  # a PlannerError
EXIT_UNEXPLAINED = 5  # learn: some trace is one no model explains (learning/noise.py); nothing was searched
EXIT_INTERRUPTED = 130  # Ctrl-C (128 + the signal's number: SIGTERM 143); the partial result is written


class ConcretizeError(Exception):
    """Base class of every error the command line reports and exits on."""

    exit_code = EXIT_BAD_INPUT

    def __init__(self, message: str, file: str | None = None, line: int | None = None) -> None:
        super().__init__(message)
        self.message = message
        self.file = file
        self.line = line

    def __str__(self) -> str:
        where = ""
        if self.file:
            where = f"{self.file}:{self.line}: " if self.line else f"{self.file}: "
        return f"{where}{self.message}"

    def located(self, file: str) -> ConcretizeError:
        """Return this error with `file` filled in when it had none."""
        if self.file is None:
            self.file = file
        return self


class InputError(ConcretizeError):
    """Malformed or inconsistent input: a PDDL file, a plan, a trace, a setting."""


class SettingError(InputError):
    """A setting out of range, named as the Python API names it (`max_arity`).

    The command line names its option instead (`--max-arity`), by `as_option`.
    """

    def __init__(self, setting: str, requirement: str) -> None:
        super().__init__(f"{setting} {requirement}")
        self.setting = setting
        self.requirement = requirement
        self.named = False  # whether `as_option` has named the option

    def as_option(self, option: str | None = None) -> SettingError:
        """This error naming the command-line option (default: `--` and the setting with dashes)."""
        self.message = f"{option or '--' + self.setting.replace('_', '-')} {self.requirement}"
        self.named = True
        return self


class UnsupportedFeatureError(InputError):
    """A PDDL feature outside typed STRIPS with the extensions of docs/spec.md §1."""


class OutputError(ConcretizeError):
    """An output that cannot be written where asked, or must not be (it is an input, or not ours)."""


class PlannerError(ConcretizeError):
    """A planner backend failed for a reason other than the task itself."""

    exit_code = EXIT_PLANNER


class Interrupted(KeyboardInterrupt):
    """A termination signal the command line turns into Ctrl-C's behaviour: stop, write the partial result."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum

    @property
    def reason(self) -> str:
        """The stop reason recorded with a partial result."""
        import signal

        return "interrupted" if self.signum == signal.SIGINT else f"interrupted by {signal.Signals(self.signum).name}"

    @property
    def exit_code(self) -> int:
        return 128 + self.signum


def line_of(text: str, offset: int) -> int:
    """1-based line number of character `offset` in `text`."""
    return text.count("\n", 0, max(offset, 0)) + 1


class InputWarning(UserWarning):
    """Input read as planners read it rather than refused: what was assumed, `FILE:LINE: ...`."""


class OutputWarning(InputWarning):
    """An output written otherwise than whole by rename (a mount point), or that loses its other hard links."""


def warn_input(message: str, file: str | None = None, line: int | None = None) -> None:
    """Warn of an assumption made on reading `file` (at `line`); the command line prints it as
    `concretize: warning: FILE:LINE: message`, once per message."""
    import warnings

    where = f"{file}:{line}: " if file and line else f"{file}: " if file else ""
    warnings.warn(InputWarning(where + message), stacklevel=2)
