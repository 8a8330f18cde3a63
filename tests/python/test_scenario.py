"""Scenario loading: the CLI's validation and one-line messages as uavpursuit.InputError, dict overrides,
the scenario's communication channel."""
import numpy as np
import pytest

import uavpursuit as up
from conftest import run_cli, scenario_path


def test_shipped_by_name_and_by_path():
    a, b = up.load_scenario("3v1_fan"), up.load_scenario(scenario_path("3v1_fan"))
    assert a.name == b.name == "3v1_fan" and a.num_pursuers == 3 and a.num_evaders == 1 and a.obs_dim == 36
    assert a.perfect_channel and a.comms == "perfect" and a.max_decisions == 480


def cli_error(uavp_bin, path):
    r = run_cli(uavp_bin, "eval", "--scenario", str(path), "--episodes", "1", expect=2)
    line = [ln for ln in r.stderr.splitlines() if ln.startswith("error: ")]
    assert len(line) == 1, r.stderr
    return line[0][len("error: "):]


@pytest.mark.parametrize("bad,replace", [
    ("capture_radius_m: 60", "capture_radius_m: -5"),
    ("capture_radius_m: 60", "capture_radius_m: 60\n  bogus_key: 1"),
    ("teams: {pursuers: 3, evaders: 1}", "teams: {pursuers: 0, evaders: 1}"),
    ("name: 3v1_fan", "name: [unclosed"),
])
def test_bad_scenario_raises_the_cli_message(uavp_bin, tmp_path, bad, replace):
    text = open(scenario_path("3v1_fan")).read()
    assert bad in text
    p = tmp_path / "bad.yaml"
    p.write_text(text.replace(bad, replace, 1))
    with pytest.raises(up.InputError) as e:
        up.load_scenario(str(p))
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith(str(p))
    assert msg == cli_error(uavp_bin, p)
    assert isinstance(e.value, ValueError)


def test_missing_file():
    with pytest.raises(up.InputError, match="no_such.yaml: cannot open"):
        up.VecEnv("no_such.yaml")


def test_overrides():
    sc = up.load_scenario("3v1_fan", overrides={"rules": {"capture_radius_m": 80.5}, "time": {"time_limit_s": 60}})
    assert sc.capture_radius_m == 80.5 and sc.time_limit_s == 60 and sc.max_decisions == 240
    assert up.load_scenario("3v1_fan").capture_radius_m == 60  # the file is untouched
    with pytest.raises(up.InputError, match=r"\(with overrides\): rules.capture_radius_m = -1: must be"):
        up.load_scenario("3v1_fan", overrides={"rules": {"capture_radius_m": -1}})
    with pytest.raises(up.InputError, match="bogus"):
        up.load_scenario("3v1_fan", overrides={"rules": {"bogus": 1}})
    with pytest.raises(up.InputError, match="must be a number, string, bool, list or dict"):
        up.load_scenario("3v1_fan", overrides={"rules": {"capture_radius_m": object()}})
    env = up.VecEnv("3v1_fan", num_envs=2, overrides={"teams": {"pursuers": 4, "evaders": 1}})
    assert env.reset()[0].shape == (2, 4, 45)
    # NumPy scalars are the numbers they hold (np.float32(80) was refused as "must be a number").
    assert up.load_scenario("3v1_fan", overrides={"rules": {"capture_radius_m": np.float32(80)}}).capture_radius_m == 80
    assert up.load_scenario("3v1_fan", overrides={"time": {"time_limit_s": np.int64(60)}}).time_limit_s == 60
    with pytest.raises(up.InputError, match="overrides: keys must be strings, got 1"):
        up.load_scenario("3v1_fan", overrides={1: 2})


def test_shipped_names_in_folders():
    assert up.load_scenario("hard/8v3").num_pursuers == 8
    assert up.load_scenario("teams/4v2").num_evaders == 2


def test_reward_overrides():
    base = up.VecEnv("3v1_fan", num_envs=2, seed=1)
    timed = up.VecEnv("3v1_fan", num_envs=2, seed=1, reward={"time": 1.0})
    base.reset(), timed.reset()
    a = np.zeros((2, 3, 3), np.float32)
    r0, r1 = base.step(a)[1], timed.step(a)[1]
    assert np.allclose(r0 - r1, 1.0 - 0.01, atol=1e-5)
    with pytest.raises(up.InputError, match="reward: bogus"):
        up.VecEnv("3v1_fan", reward={"bogus": 1})


def test_comms_channel_of_the_scenario_and_override(tmp_path):
    text = open(scenario_path("3v1_fan")).read() + "comms: {loss: 1.0, fallback: none}\n"
    p = tmp_path / "lossy.yaml"
    p.write_text(text)
    sc = up.load_scenario(str(p))
    assert not sc.perfect_channel and "loss 100" in sc.comms
    env = up.VecEnv(sc, num_envs=2, seed=1)
    obs, _ = env.reset()
    perfect = up.VecEnv("3v1_fan", num_envs=2, seed=1).reset()[0]
    # Own and evader blocks are sensed, teammate blocks come through the (total-loss) channel: zeros.
    assert np.array_equal(obs[..., :18], perfect[..., :18])
    assert (obs[..., 18:] == 0).all() and (perfect[..., 26] == 1).all()
    msgs, mask = env.received_messages(0)
    assert msgs.shape == (3, 3, 18) and np.array_equal(mask, np.eye(3, dtype=np.float32))
    # comms= overrides the file's section as `eval --comms` does.
    back = up.load_scenario(str(p), comms="perfect")
    assert back.perfect_channel
    with pytest.raises(up.InputError, match=r"comms: comms.loss"):
        up.load_scenario("3v1_fan", comms="loss: 2")
