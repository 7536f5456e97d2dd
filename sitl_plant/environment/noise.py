"""Moved to mavcore.model.noise (pure: the GCS evaluates scenario expressions too, for
`gcs reproduce`'s feasibility table); this name stays for the plant and its users."""
import sys

from mavcore.model import noise as _moved

sys.modules[__name__] = _moved
