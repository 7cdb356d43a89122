"""``observe="sensors"``: Sim, Batch and the envs return what a vehicle measures (its
estimate and its sensor readings) instead of the truth."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import parallel_api_test

import skyform
import skyform.envs
from skyform.envs import formation_v0

# the §4.1 helix (an empty scenario) flown on a noisy mocap + IMU through the EKF
SIGMA = 0.01
SENSING = f"""
[sensors.imu]
[sensors.position]
kind = "mocap"
sigma = {SIGMA}
[estimation]
kind = "ekf"
"""
EKF = "[simulation]\nduration = 10.0\n" + SENSING
# hovering at 1 m with the same sensors: the truth stays put, so a reading minus the truth
# is the sensor's noise
HOVER = '[reference]\nkind = "hover"\nposition = [0.0, 0.0, 1.0]\n' + EKF
# noiseless sensors at every step without latency, estimation "truth"
PERFECT = """
[simulation]
duration = 10.0
[sensors.imu]
accel_noise_density = 0.0
gyro_noise_density = 0.0
[sensors.position]
kind = "mocap"
sigma = 0.0
rate = 1000.0
latency = 0.0
"""


def scenario(text: str) -> skyform.Scenario:
    return skyform.Scenario.from_toml(text)


def test_the_estimate_differs_from_the_truth_by_the_sensors_noise() -> None:
    sim = skyform.Sim(scenario(HOVER), observe="sensors")
    assert sim.observe == "sensors"
    assert sim.reading_columns == [
        "imu_ax", "imu_ay", "imu_az", "imu_gx", "imu_gy", "imu_gz",
        "pos_x_meas", "pos_y_meas", "pos_z_meas", "alt_meas", "yaw_meas",
    ]
    sim.step(1000)  # 1 s for the filter to settle
    est_err, meas_err, az = [], [], []
    for _ in range(300):
        sim.step(10)  # one mocap period
        truth, est, r = sim.truth()[0], sim.state()[0], sim.readings()[0]
        assert sim.state().shape == (1, 12) and sim.readings().shape == (1, 11)
        est_err.append(est[:3] - truth[:3])
        meas_err.append(r[6:9] - truth[:3])
        assert np.all(np.isfinite(r[:9])) and np.all(np.isnan(r[9:])), r
        az.append(r[2])
    # hovering, the accelerometer reads about +g along the body z axis on average
    assert np.mean(az) == pytest.approx(9.81, abs=0.5)
    est_err, meas_err = np.array(est_err), np.array(meas_err)
    # the mocap's readings carry its σ per axis (300 samples: ±25 %)
    std = meas_err.std(axis=0)
    assert np.all((0.75 * SIGMA < std) & (std < 1.25 * SIGMA)), std
    # the EKF's estimate is off by a realistic amount: not zero, within the noise
    rms = np.sqrt(np.mean(est_err**2, axis=0))
    assert np.all((SIGMA / 20 < rms) & (rms < SIGMA)), rms


def test_observing_the_truth_is_unchanged_and_changes_no_trajectory() -> None:
    s = scenario(EKF)
    seen, plain = skyform.Sim(s, observe="sensors"), skyform.Sim(s)
    assert plain.observe == "truth"
    for _ in range(5):
        seen.step(100)
        plain.step(100)
        assert np.array_equal(plain.state(), plain.truth())
        assert np.array_equal(seen.truth(), plain.truth())
        assert np.array_equal(seen.readings(), plain.readings(), equal_nan=True)
        assert not np.array_equal(seen.state(), seen.truth())


def test_state_and_readings_are_the_run_s_sensing_columns() -> None:
    # every sensor, so that every reading column is recorded
    s = scenario(EKF + "[sensors.altimeter]\n[sensors.heading]\n").set("simulation.duration", 1.0)
    cols = ["x", "y", "z", "x_est", "y_est", "z_est", "vx_est", "vy_est", "vz_est",
            "roll_est", "pitch_est", "yaw_est"] + skyform.Sim.reading_columns
    s.set("output.columns", cols)
    ts = skyform.run(s).timeseries
    sim = skyform.Sim(s, observe="sensors")
    every = int(s.parameters()["simulation"]["output_every"])
    for row in range(1, 6):
        sim.step(every)
        est = [ts[c][row] for c in cols[3:12]]
        assert np.array_equal(sim.state()[0, :9], est), row
        assert np.array_equal(sim.truth()[0, :3], [ts[c][row] for c in "xyz"]), row
        meas = [ts[c][row] for c in skyform.Sim.reading_columns]
        assert np.all(np.isfinite(meas)), row
        assert np.array_equal(sim.readings()[0], meas), row


def test_perfect_sensors_without_a_filter_observe_the_truth() -> None:
    sim = skyform.Sim(scenario(PERFECT), observe="sensors")
    assert np.array_equal(sim.state(), sim.truth())
    for _ in range(5):
        sim.step(137)
        truth = sim.truth()
        assert np.array_equal(sim.state(), truth)
        assert np.array_equal(sim.readings()[:, 6:9], truth[:, :3])
    # settled in hover, a noiseless IMU reads g up the body z axis and no rotation
    hover = '[reference]\nkind = "hover"\nposition = [0.0, 0.0, 1.0]\n' + PERFECT
    sim = skyform.Sim(scenario(hover), observe="sensors")
    sim.step(4000)
    r = sim.readings()[0]
    assert np.allclose(r[:6], [0.0, 0.0, 9.81, 0.0, 0.0, 0.0], atol=1e-6), r
    assert np.allclose(r[6:9], [0.0, 0.0, 1.0], atol=1e-6), r


def test_readings_follow_the_seed() -> None:
    s = scenario(EKF)
    a, b = skyform.Sim(s, observe="sensors"), skyform.Sim(s, observe="sensors")
    a.reset(seed=7)
    b.reset(seed=7)
    a.step(250)
    b.step(250)
    assert np.array_equal(a.readings(), b.readings(), equal_nan=True)
    assert np.array_equal(a.state(), b.state())
    b.reset(seed=8)
    b.step(250)
    assert not np.array_equal(a.readings()[:, :9], b.readings()[:, :9])
    # a Batch world is the Sim with its seed, bit for bit
    batch = skyform.Batch(s, worlds=2, observe="sensors")
    assert batch.observe == "sensors"
    batch.reset(seed=[8, 7])
    batch.step(250)
    assert batch.readings().shape == (2, 1, 11) and batch.state().shape == (2, 1, 12)
    assert np.array_equal(batch.readings()[1], a.readings(), equal_nan=True)
    assert np.array_equal(batch.state()[1], a.state())
    assert np.array_equal(batch.truth()[1], a.truth())
    assert np.array_equal(batch.state()[0], b.state())


def test_observe_sensors_without_sensors_is_refused() -> None:
    for text in ["", "[sensors]\n", '[estimation]\nkind = "truth"\n']:
        for make in (lambda s: skyform.Sim(s, observe="sensors"),
                     lambda s: skyform.Batch(s, worlds=2, observe="sensors")):
            with pytest.raises(ValueError, match=r'observe="sensors".*\[sensors\]'):
                make(scenario(text))
    with pytest.raises(ValueError, match=r'observe="estimate": allowed "truth" or "sensors"'):
        skyform.Sim(scenario(EKF), observe="estimate")
    with pytest.raises(ValueError, match=r'observe="sensors"'):
        gymnasium.make("skyform/Tracking-v0", observe="sensors")
    with pytest.raises(ValueError, match=r'observe="sensors"'):
        formation_v0.parallel_env(observe="sensors")
    # without sensors the readings are NaN
    assert np.all(np.isnan(skyform.Sim(scenario("")).readings()))


def test_tracking_observes_the_estimate() -> None:
    s = scenario(EKF)
    env = gymnasium.make("skyform/Tracking-v0", scenario=s, observe="sensors")
    check_env(env.unwrapped, skip_render_check=True)
    truth_env = gymnasium.make("skyform/Tracking-v0", scenario=s)
    obs, _ = env.reset(seed=4)
    truth_obs, _ = truth_env.reset(seed=4)
    sim = env.unwrapped.sim
    for _ in range(20):
        a = np.array([0.3, -0.2, 0.1], np.float32)
        obs, r, term, trunc, _ = env.step(a)
        truth_obs, truth_r, *_ = truth_env.step(a)
        assert not (term or trunc)
        # the observation is built from the estimate, the reward from the truth; the
        # trajectory is the truth env's
        assert np.array_equal(sim.truth(), truth_env.unwrapped.sim.state())
        assert r == truth_r
        d = sim.desired()[0]
        want = np.concatenate([sim.state()[0, :3] - d[:3], sim.state()[0, 3:6] - d[3:6],
                               sim.state()[0, 6:]]).astype(np.float32)
        assert np.array_equal(obs, want)
        off = np.abs(obs[:3] - truth_obs[:3])
        assert 0 < off.max() < 5 * SIGMA, off
    # the vector env observes the same
    venv = skyform.envs.TrackingVectorEnv(num_envs=2, scenario=s, observe="sensors")
    vobs, _ = venv.reset(seed=4)
    single, _ = env.reset(seed=4)
    assert np.array_equal(vobs[0], single)
    a = np.zeros((2, 3), np.float32)
    vobs, *_ = venv.step(a)
    single, *_ = env.step(a[0])
    assert np.array_equal(vobs[0], single)


def test_formation_observes_the_estimate() -> None:
    s = scenario(formation_v0.PAPER_4_3 + SENSING)
    parallel_api_test(formation_v0.parallel_env(scenario=s, observe="sensors"), num_cycles=5)
    env = formation_v0.parallel_env(scenario=s, observe="sensors", control_steps=50)
    obs, _ = env.reset(seed=1)
    for _ in range(4):
        obs, rewards, terms, truncs, _ = env.step({a: np.zeros(3, np.float32) for a in env.agents})
        assert not any(terms.values())
    truth, est = env.sim.truth(), env.sim.state()
    d = env.sim.desired()
    assert np.array_equal(obs["quad_1"][:3], (est[1, :3] - d[1, :3]).astype(np.float32))
    off = np.abs(est[:, :3] - truth[:, :3])
    assert 0 < off.max() < 5 * SIGMA, off
