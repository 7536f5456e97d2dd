"""The pure part of the core: rotations, frame/unit records, airframes and trajectories.

No I/O and no pymavlink: the GCS plans with these, the offboard flies them and the plant
simulates them.
"""
