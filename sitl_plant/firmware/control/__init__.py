"""PX4-like onboard control cascade (position -> velocity -> attitude -> rate) and mixer; pure."""
