"""Rotor thrusts needed to fly a reference exactly: moved to mavcore.model.feasibility (pure, so
that `gcs reproduce 000` computes its feasibility table too); this name stays for its users."""
from mavcore.model.feasibility import (RotorDemand, required_rotor_speed_rad_s,  # noqa: F401
                                       rotor_demand)

__all__ = ["RotorDemand", "rotor_demand", "required_rotor_speed_rad_s"]
