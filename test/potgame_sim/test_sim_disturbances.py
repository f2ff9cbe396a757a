"""Seeded disturbances: OU gusts, steady wind, pose-measurement noise, rod load.

Measured (seed 0, gusts std 0.02 N / tau 0.5 s on both drones of the 0.5 m
rod pair, 10 s hover): largest drone distance from its setpoint 9.0 cm (RMS
4.3 cm; seeds 0-5: 8.4-10.9 cm), rod load up to 0.060 N against 0.04905 N at
hover (= half the rod's weight per joint), rod length error < 1e-5 m.
Steady wind: exactly the offset the clamped integral leaves (0.02 N: 3.75 cm
horizontally, 7.5 mm vertically once the z integral is clamped, ~15 s).
"""

import dataclasses
import math
from pathlib import Path

import numpy as np
import pybullet as pb
import pytest
import yaml

from potgame_sim import (ConfigError, ControllerGains, DisturbanceConfig, Disturbances,
                         DroneConfig, RatesConfig, RodConfig, Simulation, WorldConfig)
from potgame_sim.rotations import matrix_to_yaw, quat_to_matrix, wrap_angle

RATE = 240                      # control steps per second (default rates)
GUSTS = dict(gust_std_n=0.02, gust_tau_s=0.5)


def _pair(disturbance=None, rates=None, rod_mass=0.010):
    cfg = WorldConfig(drones=[DroneConfig("cf1", (0.0, 0.0, 1.0)),
                              DroneConfig("cf2", (0.0, 0.5, 1.0))],
                      rods=[RodConfig(("cf1", "cf2"), mass=rod_mass)],
                      rates=rates or RatesConfig(),
                      disturbance=disturbance or DisturbanceConfig())
    return Simulation(cfg)


def _run(sim, seconds):
    """True positions and quaternions of every drone per control step, shape (T, N, 7)."""
    out = []
    for _ in range(int(round(seconds * RATE))):
        sim.step()
        out.append([np.concatenate([sim.drone_state(n).position, sim.drone_state(n).quaternion])
                    for n in sim.drone_names])
    return np.array(out)


def _autocorr(x, lag):
    """Autocorrelation at ``lag`` of x, shape (T, ...), pooled over the other axes."""
    x = x - x.mean(axis=0)
    return float((x[:-lag] * x[lag:]).mean() / (x * x).mean())


# ---------------------------------------------------------------- the OU process
@pytest.mark.parametrize("physics_dt", [1.0 / 240.0, 1.0 / 960.0])
def test_gusts_have_the_configured_std_and_correlation_time(physics_dt):
    sigma, tau, wind = 0.02, 0.5, np.array([0.01, -0.02, 0.0])
    dist = Disturbances(DisturbanceConfig(wind_force_n=tuple(wind), gust_std_n=sigma,
                                          gust_tau_s=tau, seed=1), 20, physics_dt)
    steps = int(round(40.0 / physics_dt))                       # 80 tau per process
    forces = np.array([dist.step() for _ in range(steps)])     # (T, 20 drones, 3 axes)
    gust = forces - wind
    np.testing.assert_allclose(gust.mean(axis=(0, 1)), 0.0, atol=0.15 * sigma)
    assert gust.std() == pytest.approx(sigma, rel=0.05)
    np.testing.assert_allclose(gust.std(axis=(0, 1)), sigma, rtol=0.08)     # every axis
    lag = int(round(tau / physics_dt))
    assert _autocorr(gust, lag) == pytest.approx(math.exp(-1.0), abs=0.08)
    assert _autocorr(gust, 2 * lag) == pytest.approx(math.exp(-2.0), abs=0.08)
    tau_hat = -physics_dt / math.log(_autocorr(gust, 1))
    assert tau_hat == pytest.approx(tau, rel=0.15)
    # drones and axes are independent processes (pooled cross-correlations)
    unit = gust / gust.std(axis=0)
    assert abs((unit[:, :-1] * unit[:, 1:]).mean()) < 0.1          # neighbouring drones
    assert abs((unit[:, :, :-1] * unit[:, :, 1:]).mean()) < 0.1    # x-y and y-z


def test_gusts_start_stationary():
    dist = Disturbances(DisturbanceConfig(**GUSTS, seed=2), 2000, 1.0 / 480.0)
    assert dist.gust.std() == pytest.approx(0.02, rel=0.05)


# ------------------------------------------------------------------ all off
def test_zero_config_draws_nothing_and_leaves_the_run_unchanged(monkeypatch):
    calls = []
    real = pb.applyExternalForce
    monkeypatch.setattr(pb, "applyExternalForce",
                        lambda *a, **k: (calls.append(a[0]), real(*a, **k))[1])
    with _pair() as sim:
        states = [g.bit_generator.state for g in sim.disturbances.streams]
        monkeypatch.setattr(Disturbances, "step", lambda self: pytest.fail("gusts stepped"))
        default = _run(sim, 1.0)
        physics_steps = sim.world.steps
        assert [g.bit_generator.state for g in sim.disturbances.streams] == states
        assert sim.disturbances.samples_drawn == 0
        for n in sim.drone_names:
            pos, quat = sim.measured_pose(n)
            np.testing.assert_array_equal(pos, sim.drone_state(n).position)
            np.testing.assert_array_equal(quat, sim.drone_state(n).quaternion)
    # rotor forces only: 4 per drone per physics step, no wind force
    assert len(calls) == 4 * 2 * physics_steps
    # an explicit all-zero config with another seed runs bit for bit the same
    with _pair(DisturbanceConfig(seed=123)) as sim:
        np.testing.assert_array_equal(_run(sim, 1.0), default)
        assert sim.disturbances.samples_drawn == 0


# --------------------------------------------------------------- rod load
@pytest.mark.parametrize("physics_rate_hz, rod_mass", [(480.0, 0.010), (960.0, 0.010),
                                                       (480.0, 0.020)])
def test_hover_rod_load_is_half_the_rod_weight_per_joint(physics_rate_hz, rod_mass):
    """getConstraintState gives a force in N (not an impulse: independent of dt).

    Hand computation: the rod hangs on two ball joints, so each carries
    ``m g / 2`` = 0.010 * 9.81 / 2 = 0.04905 N, pointing up on the rod (world
    frame).
    """
    with _pair(rates=RatesConfig(physics_rate_hz, 240.0), rod_mass=rod_mass) as sim:
        _run(sim, 1.0)
        expected = 0.5 * rod_mass * sim.params.gravity
        forces = sim.rods["cf1", "cf2"].constraint_forces()
        np.testing.assert_allclose(forces, [[0, 0, expected]] * 2, atol=1e-3 * expected)
        assert sim.monitor.rod_force == pytest.approx(expected, rel=1e-3)
        summary = sim.monitor.summary()
        assert summary.rod_force_n == pytest.approx(expected, rel=1e-3)
        assert summary.max_rod_force_n == pytest.approx(expected, rel=2e-3)
        assert sim.monitor.snapshot()["rod_force_n"] == pytest.approx(expected, abs=1e-5)


def test_gusts_push_the_rod_pair_but_it_holds():
    with _pair() as sim:
        _run(sim, 0.5)
        hover_force = sim.monitor.rod_force
    with _pair(DisturbanceConfig(**GUSTS, seed=0)) as sim:
        starts = np.array([sim.config.drone(n).start for n in sim.drone_names])
        traj = _run(sim, 10.0)
        err = np.linalg.norm(traj[:, :, :3] - starts, axis=2)
        summary = sim.monitor.summary()
    assert hover_force == pytest.approx(0.04905, rel=1e-3)
    assert 0.02 < np.sqrt((err ** 2).mean()) < 0.08             # measured ~0.043 m
    assert err.max() < 0.15                                      # measured ~0.090 m
    assert summary.max_rod_force_n > 1.1 * hover_force          # measured ~0.060 N
    assert summary.max_rod_error_m < 0.005 and not summary.rod_broke
    assert not summary.crashed


def _integral_offset(force, mass, gains: ControllerGains, axis):
    """Steady position offset (m) the PID leaves under a constant force (N).

    At rest the commanded force ``m (kp e + ki I)`` balances the wind. The
    integral only grows while ``|e| < i_range`` and is clamped at
    ``i_limit``; with ``|F| / (m kp) < i_range`` it runs into the clamp when
    ``|F| / m > ki i_limit``, leaving ``e = (|F| / m - ki i_limit) / kp``.
    """
    acc = abs(force) / mass
    kp, ki, ilim = gains.kp[axis], gains.ki[axis], gains.i_limit[axis]
    assert acc / kp < gains.i_range, "integral would never engage: offset path-dependent"
    return math.copysign(max(acc - ki * ilim, 0.0) / kp, force)


@pytest.mark.parametrize("axis", [0, 2])
def test_steady_wind_leaves_only_what_the_clamped_integral_cannot_remove(axis):
    wind = np.zeros(3)
    wind[axis] = 0.02
    with _pair(DisturbanceConfig(wind_force_n=tuple(wind))) as sim:
        _run(sim, 20.0)                 # z integral: time constant kp/ki = 15 s
        for n in sim.drone_names:
            ctrl = sim.controllers[n]
            expected = np.zeros(3)
            expected[axis] = _integral_offset(wind[axis], ctrl.mass_ff, ctrl.gains, axis)
            offset = sim.drone_state(n).position - np.array(sim.config.drone(n).start)
            np.testing.assert_allclose(offset, expected, atol=1e-3)
            # the integral did all it can: clamped (against the wind)
            assert ctrl._integral[axis] == pytest.approx(-ctrl.gains.i_limit[axis])
        assert sim.disturbances.samples_drawn == 0        # steady wind: nothing random


# ---------------------------------------------------------- reproducibility
def test_the_seed_reproduces_the_run():
    def run(seed, **kw):
        with _pair(DisturbanceConfig(**GUSTS, seed=seed, **kw)) as sim:
            traj = _run(sim, 1.0)
            return traj, sim.measured_pose("cf1")[0]
    a, meas_a = run(7, pose_noise_std_m=0.01)
    b, meas_b = run(7, pose_noise_std_m=0.01)
    c, _ = run(8, pose_noise_std_m=0.01)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(meas_a, meas_b)
    assert np.abs(a[:, :, :3] - c[:, :, :3]).max() > 1e-3
    # the measurement noise has its own stream: switching it off keeps the gusts
    np.testing.assert_array_equal(run(7)[0], a)


# ------------------------------------------------------------ pose noise
def test_pose_noise_has_its_std_on_the_measured_pose_only():
    noise = DisturbanceConfig(pose_noise_std_m=0.01, yaw_noise_std_rad=0.05, seed=3)
    with _pair() as sim:
        clean = _run(sim, 4.0)
    with _pair(noise) as sim:
        dp, dyaw, dtilt, true = [], [], [], []
        for _ in range(4 * RATE):
            sim.step()
            true.append([])
            for n in sim.drone_names:
                st = sim.drone_state(n)
                pos, quat = sim.measured_pose(n)
                np.testing.assert_array_equal(sim.measured_pose(n)[0], pos)   # one per step
                rot = quat_to_matrix(quat)
                dp.append(pos - st.position)
                dyaw.append(wrap_angle(matrix_to_yaw(rot) - matrix_to_yaw(st.rotation)))
                dtilt.append(rot[2, 2] - st.rotation[2, 2])
                true[-1].append(np.concatenate([st.position, st.quaternion]))
    np.testing.assert_array_equal(np.array(true), clean)          # true state untouched
    dp, dyaw = np.array(dp), np.array(dyaw)                       # 1920 samples each
    np.testing.assert_allclose(dp.std(axis=0), 0.01, rtol=0.1)
    np.testing.assert_allclose(dp.mean(axis=0), 0.0, atol=0.001)
    assert dyaw.std() == pytest.approx(0.05, rel=0.1)
    assert abs(dyaw.mean()) < 0.005
    # yaw noise is a rotation about world z: roll and pitch are untouched
    np.testing.assert_allclose(dtilt, 0.0, atol=1e-12)


# --------------------------------------------------------------- config
@pytest.mark.parametrize("kw, field", [
    (dict(gust_std_n=-1), "disturbance.gust_std_n"),
    (dict(gust_std_n=float("nan")), "disturbance.gust_std_n"),
    (dict(gust_std_n=True), "disturbance.gust_std_n"),
    (dict(gust_std_n="0.1"), "disturbance.gust_std_n"),
    (dict(gust_tau_s=0.0), "disturbance.gust_tau_s"),
    (dict(gust_tau_s=-0.5), "disturbance.gust_tau_s"),
    (dict(pose_noise_std_m=-0.01), "disturbance.pose_noise_std_m"),
    (dict(yaw_noise_std_rad=float("inf")), "disturbance.yaw_noise_std_rad"),
    (dict(wind_force_n=(0.0, 0.1)), "disturbance.wind_force_n"),
    (dict(wind_force_n=(0.0, float("nan"), 0.0)), "disturbance.wind_force_n[1]"),
    (dict(wind_force_n="abc"), "disturbance.wind_force_n"),
    (dict(wind_force_n=(True, False, False)), "disturbance.wind_force_n[0]"),   # not 1 N
    (dict(wind_force_n=("0.1", 0.0, 0.0)), "disturbance.wind_force_n[0]"),
    (dict(seed=-1), "disturbance.seed"),
    (dict(seed=1.5), "disturbance.seed"),
    (dict(seed=True), "disturbance.seed"),
])
def test_bad_disturbance_values_name_the_field(kw, field):
    cfg = WorldConfig(drones=[DroneConfig("cf1")], disturbance=DisturbanceConfig(**kw))
    with pytest.raises(ConfigError) as err:
        cfg.validate()
    assert err.value.field == field
    assert str(err.value).startswith(field + ":")


def test_error_message_and_defaults():
    with pytest.raises(ConfigError, match=r"^disturbance\.gust_std_n: must be >= 0, got -1$"):
        DisturbanceConfig(gust_std_n=-1).validate("disturbance")
    off = DisturbanceConfig()
    off.validate("disturbance")
    assert not off.forces_enabled and not off.noise_enabled
    assert WorldConfig().disturbance == off
    assert DisturbanceConfig(wind_force_n=(0, 0, 0.01)).forces_enabled


def test_sim_yaml_disturbance_defaults_are_the_code_defaults():
    path = Path(__file__).resolve().parents[2] / "config" / "sim.yaml"
    params = yaml.safe_load(path.read_text())["sim_node"]["ros__parameters"]["disturbance"]
    defaults = dataclasses.asdict(DisturbanceConfig())
    defaults["wind_force_n"] = list(defaults["wind_force_n"])
    assert params == defaults
