"""Pure environment models: wind, gusts, turbulence, additive disturbances, scenarios (no I/O)."""
