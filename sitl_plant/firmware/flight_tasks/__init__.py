"""PX4's flight tasks beyond the auto modes (src/modules/flight_mode_manager/tasks/): Orbit
(orbit.py) and AutoFollowTarget (follow_target.py); the manual modes' tasks are in
sitl_plant/firmware/manual_control.py. Pure: setpoints from the state, no I/O."""
