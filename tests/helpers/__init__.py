"""Helpers shared by several test modules. Not tests: pytest collects only tests/test_*.py, and a
test module imports these, never another test module."""
