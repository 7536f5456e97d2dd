"""Bad scenario files fail with a clear error: file, key, what is wrong, how to fix."""
import pytest

from sitl_plant.environment import ScenarioError, load_scenario

CASES = [
    # (file body after the description line, key named in the error, fragment of the problem)
    ('colour = "red"', "colour", "unknown key"),
    ('[[disturbance]]\nforce_q = "1"', "disturbance[0].force_q", "unknown key"),
    ('[[disturbance]]\nforce_x = "__import__(\'os\')"', "disturbance[0].force_x",
     "unknown function"),
    ('[[disturbance]]\nforce_x = "sin(w*t)"', "disturbance[0].force_x", "unknown name"),
    ('[[disturbance]]\nframe = "enu"\nforce_x = 1', "disturbance[0].frame", "not allowed"),
    ('[[disturbance]]\nsign = 2\nforce_x = 1', "disturbance[0].sign", "not 1 or -1"),
    ('[[disturbance]]\nframe = "ned"', "disturbance[0].force_x", "no channel"),
    ('[[disturbance]]\nunits = "acceleration"\nforce_x = 1', "disturbance[0].mass_kg", "missing"),
    ('[[disturbance]]\nkind = "gauss_markov"\nsigma = { force_w = 1.0 }\ntau_s = 1.0',
     "disturbance[0].sigma.force_w", "unknown key"),
    ('[[disturbance]]\nkind = "step"\nstart_s = -1\ntorque_nm = [1, 0, 0]',
     "disturbance[0].start_s", "must be >= 0"),
    ('[[wind]]\nkind = "hurricane"', "wind[0].kind", "not allowed"),
    ('[[wind]]\nkind = "constant"\nned_m_s = [1, 2]', "wind[0].ned_m_s", "list of 3"),
    ('[[wind]]\nkind = "constant"\nned_m_s = [1, "a", 0]', "wind[0].ned_m_s[1]", "not a number"),
    ('[[wind]]\nkind = "gauss_markov"\nsigma_m_s = 1.0\ntau_s = 0', "wind[0].tau_s", "> 0"),
    ('[[wind]]\nkind = "dryden"\nairspeed_m_s = 5\naltitude_m = 1000\nintensity = "light"',
     "wind[0].altitude_m", "outside"),
    ('[[wind]]\nkind = "dryden"\nairspeed_m_s = 5\naltitude_m = 10\nintensity = "extreme"',
     "wind[0].intensity", "not allowed"),
    ('[mismatch]\nmass_scale = -0.3', "mismatch.mass_scale", "> 0"),
    ('[[fault]]\ntime_s = 1\nchannel = "elevator"\ntype = "bias"\nvalue = 1\nunit = "rad"',
     "fault[0].channel", "not allowed"),
    ('[signals]\nt = "1"', "signals.t", "bad signal name"),
    ('seed = -4', "seed", "non-negative integer"),
    ('mismatch = 1.3', "mismatch", "must be a table"),
    ('[payload]\nmass = 0.6', "payload.mass", "unknown key"),
    ('[payload]\nmass_kg = 0', "payload.mass_kg", "> 0"),
    ('[payload]\ncable_length_m = "long"', "payload.cable_length_m", "not a number"),
    ('[payload]\ncable_damping_n_s_m = -1', "payload.cable_damping_n_s_m", ">= 0"),
    ('[payload]\nattach_frd_m = [0, 0]', "payload.attach_frd_m", "list of 3"),
    ('[payload]\nreset_offset_ned_m = [0.25, 0, nan]', "payload.reset_offset_ned_m[2]",
     "not a number"),
    ('payload = 0.6', "payload", "must be a table"),
    ('[[disturbance]]\ntarget = "payload"\nforce_x = 1', "disturbance[0].target",
     "without a [payload] table"),
    ('[payload]\n[[disturbance]]\ntarget = "cable"\nforce_x = 1', "disturbance[0].target",
     "not allowed"),
    ('[payload]\n[[disturbance]]\ntarget = "payload"\ntorque_x = 1', "disturbance[0].target",
     "torque on the payload"),
    ('[payload]\n[[disturbance]]\ntarget = "payload"\nkind = "linear_drag"\n'
     'force_n_per_m_s = 1', "disturbance[0].kind", "linear_drag"),
]


@pytest.mark.parametrize("body, key, problem", CASES)
def test_bad_file_names_file_key_problem_and_fix(tmp_path, body, key, problem):
    path = tmp_path / "bad.toml"
    path.write_text('description = "broken on purpose"\n' + body + "\n")
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    msg = str(info.value)
    assert msg.startswith(f"{path}: {key}: "), msg
    assert problem in msg and "Fix: " in msg, msg


def test_missing_description_and_bad_toml(tmp_path):
    path = tmp_path / "x.toml"
    path.write_text("seed = 1\n")
    with pytest.raises(ScenarioError, match="description: missing"):
        load_scenario(path)
    path.write_text("description = \n")
    with pytest.raises(ScenarioError, match="not valid TOML"):
        load_scenario(path)


def test_unknown_name_lists_the_shipped_ones():
    with pytest.raises(ScenarioError, match="calm"):
        load_scenario("no_such_scenario")
    with pytest.raises(ScenarioError, match="no such scenario file"):
        load_scenario("/nonexistent/dir/x.toml")
