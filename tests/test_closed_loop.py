"""sitl_plant.closed_loop.ClosedLoop: the one loop the plant process, the harnesses and the
benchmarks step (docs/closed-loop.md)."""
from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

from mavcore.model.airframe import load_airframe
from sitl_plant.closed_loop import ClosedLoop, accelerating, start_state
from sitl_plant.environment import load_scenario
from sitl_plant.firmware.sensors import TYPE_WRONG, UNIT_GYRO
from sitl_plant.firmware.setpoints import TrajectorySetpoint
from sitl_plant.simulator import Plant

ROOT = Path(__file__).resolve().parent.parent
AF = load_airframe("seed002")
HOLD = (0.0, 0.0, -10.0)
STEPPING = ("advance_to", "_control", "_steps", "_actuated", "_update_estimate", "_update_imu",
            "view", "landed", "restart", "fly_offboard", "fly_period")


def _loop(scenario: str = "seed002_gust") -> ClosedLoop:
    return ClosedLoop(AF, load_scenario(scenario, 3), seed=3)


def _hover(loop: ClosedLoop, seconds: float) -> list:
    """Hold HOLD with an OFFBOARD position setpoint from now; the states at every 10 ms."""
    sp = TrajectorySetpoint(HOLD, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.0, 0.0)
    out = []
    for _ in range(round(seconds * 100)):
        loop.fly_period(sp, loop.sim_us + 10_000, first=not loop.commander.armed)
        out.append(loop.state)
    return out


def test_the_plant_steps_with_the_closed_loop_not_a_copy():
    assert issubclass(Plant, ClosedLoop)
    for name in STEPPING:
        assert getattr(Plant, name) is getattr(ClosedLoop, name), name


def test_the_closed_loop_does_no_io():
    tree = ast.parse((ROOT / "sitl_plant" / "closed_loop.py").read_text())
    names = {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    names |= {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
    assert "mavcore.model.state" in names   # the walk sees the imports
    # pymavlink's dialect is allowed for the wire's names (MAV_RESULT_*), not its I/O (mavutil)
    io = {"pymavlink.mavutil", "socket", "select", "subprocess", "mavcore.link",
          "mavcore.fastcodec", "sitl_plant.simulator", "sitl_plant.firmware.mavlink_receiver",
          "sitl_plant.firmware.telemetry", "sitl_plant.firmware.lockstep"}
    assert not {n for n in names if n.split(".")[0] in io or n in io}
    code = ("import sys\nfor m in ('socket', 'select', 'pymavlink.mavutil'): sys.modules[m] = None\n"
            "import sitl_plant.closed_loop")
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT)


def test_a_trial_does_not_depend_on_when_it_is_restarted():
    """restart() puts the scenario clock, its generators and the control grid at the trial's
    start: a trial restarted after an odd stretch of flight flies the same floats."""
    early, late = _loop("dryden_light"), _loop("dryden_light")   # turbulence: seeded noise
    s0 = start_state(late.model, HOLD, 0.0)
    early.restart(s0)
    _hover(late, 0.5)
    late.advance_to(late.sim_us + 3_000)            # off the 4 ms control grid
    late.restart(s0)
    assert late.sim_us == 503_000 and late.reset_us == late.sim_us
    assert _hover(early, 2.0) == _hover(late, 2.0)


def test_restart_clears_injected_faults_and_rearms_the_scenarios():
    loop = _loop()
    loop.restart(start_state(loop.model, HOLD, 0.0))
    _hover(loop, 0.3)
    ok, _ = loop.faults.inject(UNIT_GYRO, TYPE_WRONG, 0, loop.sim_us * 1e-6, loop.state)
    assert ok and loop.faults.active
    loop.restart(start_state(loop.model, HOLD, 0.0))
    assert not loop.faults.active
    (onset, fault), = loop.faults.scheduled   # seed002_gust: roll bias 0.2 rad at 10 s
    assert (fault.channel, fault.type, fault.value) == ("roll", "bias", 0.2)
    assert onset == pytest.approx(loop.sim_us * 1e-6 + 10.0)
    loop.restart(start_state(loop.model, HOLD, 0.0), faults=())
    assert loop.faults.scheduled == [] and not loop.faults.active


def test_the_reset_tilt_is_denied_where_the_plant_denies_it():
    model = AF
    air = start_state(model, HOLD, 0.0)
    ground = start_state(model, (0.0, 0.0, 0.0), 0.0)
    assert ground.rotor_rad_s == (0.0,) * 4 and air.rotor_rad_s[0] == model.hover_rotor_rad_s
    assert accelerating(model, ground, (1.0, 0.0, 0.0)) is None
    assert accelerating(model, air, (0.0, 0.0, 20.0)) is None        # upside down
    assert accelerating(model, air, (100.0, 0.0, 0.0)) is None       # beyond the thrust
    tilted = accelerating(model, air, (3.0, 0.0, 0.0))
    assert tilted.q_wxyz[2] < 0.0 and tilted.rotor_rad_s[0] > air.rotor_rad_s[0]   # nose down
