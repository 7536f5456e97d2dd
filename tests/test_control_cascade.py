"""Cascade wiring: parameters -> gains, non-finite inputs never reach a motor, dt clamps,
parameter table, tuning helper, and the control package's independence from pymavlink."""
import itertools
import math
import subprocess
import sys

import pytest

from sitl_plant.firmware.control import params, tuning
from sitl_plant.firmware.control.cascade import Cascade, gains_from_params
from sitl_plant.firmware.control.mixer import Mixer
from mavcore.model.airframe import list_airframes, load_airframe
from mavcore.model.state import VehicleState

NAN, INF = math.nan, math.inf
BAD = (NAN, INF, -INF)


def _cascade(name="x500"):
    return Cascade.for_airframe(load_airframe(name))


def _finite_cmd(cmd):
    return len(cmd) == 4 and all(math.isfinite(u) and 0.0 <= u <= 1.0 for u in cmd)


def test_parameter_table_is_unique_and_used():
    names = [p.name for p in params.CONTROL_PARAMS]
    assert len(names) == len(set(names))
    # Every declared parameter changes the gains (none is declared and then ignored).
    base = gains_from_params({})
    for p in params.CONTROL_PARAMS:
        other = p.default + 0.5 * (p.max - p.default) if p.max > p.default else p.min
        assert gains_from_params({p.name: other}) != base, p.name


def test_rate_k_scales_p_i_d_but_not_ff():
    g = gains_from_params({"MC_ROLLRATE_K": 2.0, "MC_ROLLRATE_FF": 0.1})
    assert g.rate.p[0] == 0.3 and g.rate.i[0] == 0.4 and g.rate.d[0] == 0.006
    assert g.rate.ff[0] == 0.1


def test_airframe_params_then_explicit_values_override_defaults():
    af = load_airframe("seed000")
    c = Cascade.for_airframe(af, {"MPC_XY_P": 0.5})
    assert c.gains.position.pos_p[0] == 0.5
    for name, value in af.params.items():
        if name == "MPC_THR_HOVER":
            assert c.gains.position.thr_hover == value


@pytest.mark.parametrize("name", list_airframes())
def test_airframe_params_are_known_and_in_range(name):
    defs = {p.name: p for p in params.CONTROL_PARAMS}
    for pname, value in load_airframe(name).params.items():
        if pname in defs:
            assert defs[pname].min <= value <= defs[pname].max, pname


def test_tuning_reference_matches_the_x500_file_and_px4_normalisation():
    x500 = load_airframe("x500")
    ref = tuning.authority_rad_s2(x500)
    assert all(math.isclose(a, b, rel_tol=1e-3) for a, b in zip(ref, tuning.X500_AUTHORITY_RAD_S2))
    unit = tuning.px4_torque_unit(Mixer.from_airframe(x500).mix_matrix)
    assert all(math.isclose(a, b, rel_tol=1e-9) for a, b in zip(unit, tuning.PX4_UNIT_X500))
    # On a '+' frame PX4's roll unit drives the two side rotors +-1, ours +-0.5.
    plus = tuning.px4_torque_unit(Mixer.from_airframe(load_airframe("seed001")).mix_matrix)
    assert math.isclose(plus[0], 2.0, rel_tol=1e-9) and math.isclose(plus[2], 2.0, rel_tol=1e-9)


def test_suggested_gains_keep_the_physical_loop_gain():
    d = params.default_values()
    for name in list_airframes():
        af = load_airframe(name)
        s = tuning.suggest_params(af)
        alpha = tuning.authority_rad_s2(af)
        for i, axis in enumerate(("ROLL", "PITCH", "YAW")):
            k_ref = d[f"MC_{axis}RATE_P"] * tuning.PX4_UNIT_X500[i] * tuning.X500_AUTHORITY_RAD_S2[i]
            assert math.isclose(s[f"MC_{axis}RATE_P"] * alpha[i], k_ref, rel_tol=1e-3)


def test_bad_setpoints_state_and_dt_never_give_nan_motors():
    c = _cascade()
    good = VehicleState.at_rest((0.0, 0.0, -2.0))
    bad_states = [good._replace(pos_ned_m=(NAN, 0.0, 0.0)),
                  good._replace(vel_ned_m_s=(0.0, INF, 0.0)),
                  good._replace(q_wxyz=(NAN, NAN, NAN, NAN)),
                  good._replace(q_wxyz=(0.0, 0.0, 0.0, 0.0)),
                  good._replace(omega_frd_rad_s=(INF, -INF, NAN))]
    for state, v, dt in itertools.product([good] + bad_states, BAD + (0.3,), BAD + (0.004, 0.0)):
        for cmd in (c.update_position((v, 0.0, -2.0), (NAN, NAN, v), (v, v, NAN), v, v, state, dt),
                    c.update_attitude((v, 0.0, 0.0, 1.0), v, v, state, dt),
                    c.update_rates((v, v, 0.0), v, state, dt),
                    c.update_torque((v, 0.0, v), v)):
            assert _finite_cmd(cmd)
    # And the cascade still flies afterwards: a clean state and setpoint give a sane hover.
    c.reset()
    cmd = c.update_position((0.0, 0.0, -2.0), (NAN,) * 3, (NAN,) * 3, 0.0, NAN, good, 0.004)
    assert _finite_cmd(cmd) and all(abs(u - c.gains.position.thr_hover) < 0.05 for u in cmd)


def test_invalid_position_setpoint_falls_back_to_the_failsafe():
    c = _cascade()
    state = VehicleState.at_rest((0.0, 0.0, -2.0))
    c.update_position((1.0, NAN, -2.0), (NAN,) * 3, (NAN,) * 3, 0.0, 0.0, state, 0.004)
    pos = c.status.position
    assert pos is not None and pos.valid and pos.vel_sp_ned_m_s == (0.0, 0.0, 0.0)


def test_position_law_runs_at_its_own_period():
    c = _cascade()
    state = VehicleState.at_rest((0.0, 0.0, -2.0))
    outs = []
    for _ in range(10):   # 250 Hz ticks, 50 Hz position law: evaluated at ticks 0 and 5
        c.update_position((0.0, 0.0, -2.5), (NAN,) * 3, (NAN,) * 3, 0.0, NAN, state, 0.004)
        outs.append(c.status.position)
    assert outs[0] is outs[4] and outs[5] is not outs[4] and outs[5] is outs[9]


def test_control_package_imports_without_pymavlink():
    # A None entry in sys.modules makes any `import pymavlink` raise ImportError.
    code = ("import sys; sys.modules['pymavlink'] = None\n"
            "import sitl_plant.firmware.control.cascade, sitl_plant.firmware.control.tuning\n"
            "print('imported')")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0 and out.stdout.strip() == "imported", out.stderr


def test_every_parameter_is_documented():
    from pathlib import Path
    doc = (Path(__file__).resolve().parent.parent / "docs" / "onboard-control.md").read_text()
    missing = [p.name for p in params.CONTROL_PARAMS if f"| {p.name} |" not in doc]
    assert not missing
