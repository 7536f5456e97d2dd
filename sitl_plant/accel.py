"""The optional C accelerators (setup.py), loaded the same way everywhere: None when the
extension was not built or SITL_PURE_PYTHON=1 asks for the pure-Python reference."""
from __future__ import annotations

import importlib
import os
from types import ModuleType


def load_accelerator(module: str) -> ModuleType | None:
    """The extension module (dotted name), or None: not built, or SITL_PURE_PYTHON=1."""
    if os.environ.get("SITL_PURE_PYTHON") == "1":
        return None
    try:
        return importlib.import_module(module)
    except ImportError:
        return None
