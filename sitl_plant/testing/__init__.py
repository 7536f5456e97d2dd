"""Helpers for link-level tests: minimal MAVLink peers used by tests and benchmarks."""
