"""offboard: see README.md."""
