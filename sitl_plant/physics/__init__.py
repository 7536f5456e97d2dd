"""Pure vehicle physics: records, airframes, rigid-body dynamics and the RK4 step (no I/O)."""
