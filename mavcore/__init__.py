"""The shared core the three processes stand on: a MAVLink component runtime.

- the link and endpoint (link), the parameter definitions, store and protocol (params),
  the per-period fast codecs (fastcodec), the project's own MAVLink numbers beside pymavlink's
  enums (wire), the PX4 custom-mode codec (px4_mode), process helpers (process), the process
  spawner (spawn) and geodesy (geo);
- mavcore.model, the pure part (no I/O, no pymavlink): rotations, frame and unit records, the
  airframe record and loader, gravity, and the reference trajectories.

Nothing here imports sitl_plant, offboard or gcs_cli (tests/test_architecture.py).
"""
