"""The one I/O module of the controller package: learner memory to and from a JSON file.

JSON rather than npz: the memory is a few channels x a few thousand floats, readable by a GCS
without numpy, and floats round-trip exactly (repr).
"""
from __future__ import annotations

import json
import os


def save_state(path: str, state: dict) -> None:
    """Write state atomically (temporary file + rename), so a snapshot is never half written."""
    tmp = f"{path}.tmp"
    with open(tmp, "w", encoding="utf-8") as fh:
        # dumps, not dump: only the one-shot encoder is the C one (json.dump streams through
        # the pure-Python encoder, ~10x slower for thousands of floats); same bytes either way.
        fh.write(json.dumps({"format": "offboard-learner-v1", **state}))
    os.replace(tmp, path)


def load_state(path: str) -> dict:
    with open(path, encoding="utf-8") as fh:
        data = json.load(fh)
    if data.pop("format", None) != "offboard-learner-v1":
        raise ValueError(f"{path}: not an offboard learner memory file")
    return data
