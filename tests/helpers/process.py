"""Client processes run to completion with a bound, so that a hung client cannot hang CI."""
from __future__ import annotations

import signal
import subprocess
import sys
from pathlib import Path

import pytest

GCS = [sys.executable, "-m", "gcs_cli.cli"]   # the `gcs` command, as its entry point runs it


def sigint_restored() -> None:
    """preexec_fn of a child a test stops with SIGINT (a Ctrl-C): SIGINT back to its default
    before exec. A job that a non-interactive shell starts in the background (`make test &`)
    inherits SIGINT ignored, and Python then installs no KeyboardInterrupt handler, so the
    child would never see the Ctrl-C; with this it does, however the suite was launched."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def run_client(args: list[str], timeout_s: float, cwd: Path | None = None,
               stdin_text: str | None = None) -> subprocess.CompletedProcess:
    """Run a client process to completion; fail the test (with its output) if it outlives
    timeout_s, so that a hung client cannot hang CI."""
    try:
        return subprocess.run(args, capture_output=True, text=True, timeout=timeout_s,
                              cwd=cwd, input=stdin_text)
    except subprocess.TimeoutExpired as exc:
        out = exc.stdout.decode(errors="replace") if isinstance(exc.stdout, bytes) else exc.stdout
        err = exc.stderr.decode(errors="replace") if isinstance(exc.stderr, bytes) else exc.stderr
        pytest.fail(f"{args[:3]} did not finish within {timeout_s} s\n--- stdout ---\n{out}\n"
                    f"--- stderr ---\n{err}", pytrace=False)


def gcs(*args, timeout_s: float = 60.0) -> subprocess.CompletedProcess:
    """`gcs ARGS` as a real process (the gcs_cli.cli parser and main), bounded by timeout_s."""
    return run_client([*GCS, *map(str, args)], timeout_s)
