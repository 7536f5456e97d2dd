"""Simulated PX4-like quadrotor: physics, environment, firmware and MAVLink links."""
