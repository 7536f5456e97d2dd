"""Studies: the pure harnesses and the scripts that reproduce the papers' tables.

Not part of any runtime process: these import the plant's physics and firmware (through
sitl_plant) and the offboard's laws, and fly them without a link (harness, attitude_harness) to
produce docs/controllers/results-*.md. The processes never import this package.
"""
