"""PX4-like firmware: commander, parameters, onboard control, offboard handling, links."""
