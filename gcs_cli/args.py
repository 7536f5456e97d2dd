"""Command-line helpers shared by the gcs subcommands: key=value pairs, name checks, and the one
table of exit codes every subcommand keeps to (printed by `gcs --help`, docs/user-guide.md).

A failure is a GcsError (one line for a person, naming the fix); its class says the exit code:
GcsError itself 1, UsageError 2, FilesError 3 (``exit_code(exc)``).
"""
from __future__ import annotations

from contextlib import contextmanager
from pathlib import Path
from typing import Iterator, Sequence

from gcs_cli.connection import GcsError

EXIT_OK = 0
EXIT_REFUSED = 1        # the vehicle, the flight or the plan said no
EXIT_USAGE = 2          # argparse's own code
EXIT_FILES = 3
EXIT_INTERRUPTED = 130  # 128 + SIGINT, as a shell reports Ctrl-C
EXIT_OUTPUT_CLOSED = 141  # 128 + SIGPIPE (mavcore.process.output_closed)

EXIT_CODES = (
    (EXIT_OK, "done (a plan: feasible)"),
    (EXIT_REFUSED, "the vehicle, the flight or the plan said no: a refused command, a failed "
                   "step or iteration, an infeasible or unbounded trajectory, no vehicle "
                   "answering, nothing to show"),
    (EXIT_USAGE, "usage: a bad option, value or name (kind, key, airframe, scenario, "
                 "parameter, controller, mode, campaign id, mission file content); nothing "
                 "flew"),
    (EXIT_FILES, "files: a file or the trial store cannot be read or written (missing, "
                 "permissions, a full disk)"),
    (EXIT_INTERRUPTED, "interrupted (Ctrl-C); the store keeps every finished iteration"),
    (EXIT_OUTPUT_CLOSED, "the reader of the output went away (`gcs trial list | head`): a "
                         "quiet stop, as for a Unix tool ended by SIGPIPE"),
)


def exit_codes_text(width: int = 79) -> str:
    """The exit-code table as plain text, wrapped to width (the `gcs --help` epilog)."""
    import textwrap
    return "exit status:\n" + "\n".join(
        textwrap.fill(text, width, initial_indent=f"  {code:>3}  ", subsequent_indent=" " * 7)
        for code, text in EXIT_CODES)


class UsageError(GcsError):
    """A bad option, value or name; nothing was flown or written (exit 2, as argparse)."""

    exit_code = EXIT_USAGE


class FilesError(GcsError):
    """A file or the trial store cannot be read or written (exit 3)."""

    exit_code = EXIT_FILES


@contextmanager
def writing(what: str | Path) -> Iterator[None]:
    """Turn an OSError of the block (a directory that cannot be made, a file that cannot be
    written) into one FilesError line naming the file and the fix."""
    try:
        yield
    except OSError as exc:
        raise FilesError(f"cannot write {exc.filename or what}: {exc.strerror or exc}; fix: "
                         "check the path and its permissions") from None


def exit_code(exc: BaseException) -> int:
    """The exit code of a failure: its class's exit_code, 1 for any other GcsError."""
    return getattr(exc, "exit_code", EXIT_REFUSED)


def parse_pairs(items: Sequence[str], option: str = "--set", error: type = UsageError,
                example: str = "radius_m=2") -> dict[str, str]:
    """['key=value', ...] -> {key: value}; an item without '=' raises error naming the option."""
    out: dict[str, str] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise error(f"{option} {item!r}: expected key=value, e.g. {option} {example}")
        out[key.strip()] = value.strip()
    return out


def mode_name(text: str) -> str:
    """argparse type of `gcs mode NAME`: a flight mode gcs_cli.action knows (exit 2 with a
    did-you-mean otherwise, before any connection)."""
    import argparse
    from gcs_cli.action import MODE_NAMES
    from mavcore.model.trajectories.fields import did_you_mean
    if text.lower() in MODE_NAMES:
        return text
    known = sorted(MODE_NAMES)
    raise argparse.ArgumentTypeError(f"unknown mode {text!r}{did_you_mean(text.lower(), known)};"
                                     f" known: {', '.join(known)}")


def check_airframe(name: str, option: str = "--airframe"):
    """The airframe a name or .toml path gives (mavcore.model.airframe), checked before anything
    is spawned; UsageError with a did-you-mean for an unknown name, or the file's problem."""
    from mavcore.model.airframe import list_airframes, load_airframe
    from mavcore.model.trajectories.fields import did_you_mean
    text = str(name)
    shipped = list_airframes()
    if not (text.endswith(".toml") or Path(text).exists() or text in shipped):
        raise UsageError(f"{option} {text}: no such airframe{did_you_mean(text, shipped)}; "
                         f"fix: use one of {', '.join(shipped)} or a path to a .toml file")
    if text not in shipped and not Path(text).is_file():
        raise FilesError(f"{option} {text}: no such airframe file; fix: check the path, or use "
                         f"one of {', '.join(shipped)}")
    try:
        return load_airframe(text)
    except ValueError as exc:   # AirframeError: the file's problem, named in the text
        unreadable = isinstance(exc.__cause__, OSError)
        raise (FilesError if unreadable else UsageError)(f"{option} {exc}") from None
