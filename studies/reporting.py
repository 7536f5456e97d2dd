"""The report scripts' old ``--write`` (it wrote their tables into docs/controllers/results-*.md).

The results pages now point to the generated report of `gcs reproduce` (docs/reproduction/,
every row flown through the real processes); the scripts print their in-process harness tables
only, and ``--write`` is refused with a one-line message that names the command to use, before
anything runs, so nothing re-adds the old generated sections to the pages.
"""
from __future__ import annotations

import argparse


def add_write_flag(ap: argparse.ArgumentParser, paper: str) -> None:
    ap.add_argument("--write", action="store_true",
                    help=f"gone: `gcs reproduce {paper}` writes the results (docs/reproduction/)")


def refuse_write(ap: argparse.ArgumentParser, args, paper: str) -> None:
    """Exit 2 with one line when --write is given (argparse's error: usage is on stderr too)."""
    if args.write:
        ap.exit(2, f"{ap.prog}: --write no longer writes docs/controllers/results-seed{paper}.md: "
                f"its tables come from `gcs reproduce {paper} --out docs/reproduction` "
                f"(docs/reproduction/seed{paper}.md); without --write this prints the in-process "
                "harness tables\n")
