"""Command-line helpers shared by the gcs subcommands."""
from __future__ import annotations

from typing import Sequence

from gcs_cli.connection import GcsError


def parse_pairs(items: Sequence[str], option: str = "--set", error: type = GcsError,
                example: str = "radius_m=2") -> dict[str, str]:
    """['key=value', ...] -> {key: value}; an item without '=' raises error naming the option."""
    out: dict[str, str] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise error(f"{option} {item!r}: expected key=value, e.g. {option} {example}")
        out[key.strip()] = value.strip()
    return out
