"""Client processes run to completion with a bound, so that a hung client cannot hang CI."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

GCS = [sys.executable, "-m", "gcs_cli.cli"]   # the `gcs` command, as its entry point runs it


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
