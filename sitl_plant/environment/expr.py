"""Moved to mavcore.model.expr (pure: the GCS evaluates scenario expressions too, for
`gcs reproduce`'s feasibility table); this name stays for the plant and its users."""
import sys

from mavcore.model import expr as _moved

sys.modules[__name__] = _moved
