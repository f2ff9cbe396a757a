"""Crazyflie parameters, the X mixer and the PyBullet body's mass properties."""

import math

import numpy as np
import pytest

from potgame_sim.crazyflie import CrazyflieParams, Mixer


def test_published_numbers():
    p = CrazyflieParams()
    assert p.mass == 0.027 and p.arm == 0.0397
    assert p.kf == 3.16e-10 and p.km == 7.94e-12
    assert p.inertia == (1.4e-5, 1.4e-5, 2.17e-5)
    assert p.hover_rpm == pytest.approx(14468, rel=2e-3)
    assert p.max_rpm == pytest.approx(21703, rel=2e-3)
    assert p.max_total_thrust == pytest.approx(0.595, rel=3e-3)


def test_mixer_round_trip():
    mixer = Mixer()
    rng = np.random.default_rng(0)
    for _ in range(50):
        f = rng.uniform(0.02, 0.12, 4)
        thrust, torque = mixer.wrench_from_thrusts(f)
        np.testing.assert_allclose(mixer.thrusts_from_wrench(thrust, torque), f, atol=1e-12)
    f = rng.uniform(0.0, mixer.f_max, 4)
    np.testing.assert_allclose(mixer.thrusts_from_rpm(mixer.rpm_from_thrusts(f)), f, rtol=1e-12)


def test_mixer_signs():
    """Front rotors up -> nose up (negative pitch torque about +y in FLU)."""
    mixer = Mixer()
    h = 0.06
    _, tau = mixer.wrench_from_thrusts([h + 0.01, h, h, h + 0.01])   # M1, M4 = front
    assert tau[1] < 0 and abs(tau[0]) < 1e-15
    _, tau = mixer.wrench_from_thrusts([h, h, h + 0.01, h + 0.01])   # M3, M4 = left
    assert tau[0] > 0
    _, tau = mixer.wrench_from_thrusts([h, h + 0.01, h, h + 0.01])   # M2, M4 = CW props
    assert tau[2] > 0


def test_mixer_clips_at_max_rpm():
    mixer = Mixer()
    p = mixer.params
    f = mixer.thrusts_from_wrench(2.0, np.zeros(3))
    np.testing.assert_allclose(f, p.max_rotor_thrust)
    assert mixer.rpm_from_thrusts(f).max() == pytest.approx(p.max_rpm)
    assert mixer.rpm_from_thrusts([1.0, 0, 0, 0])[0] == pytest.approx(p.max_rpm)
    # a huge yaw demand is dropped before roll/pitch and stays within limits
    f = mixer.thrusts_from_wrench(p.weight, [1e-4, 0.0, 1.0])
    assert f.min() >= 0 and f.max() <= mixer.f_max + 1e-15
    thrust, tau = mixer.wrench_from_thrusts(f)
    assert thrust == pytest.approx(p.weight) and tau[0] == pytest.approx(1e-4)
    # negative thrust is impossible
    assert mixer.thrusts_from_wrench(-1.0, np.zeros(3)).min() == 0.0


def test_body_mass_properties():
    import pybullet as pb

    from potgame_sim.drone_body import DroneBody
    client = pb.connect(pb.DIRECT)
    try:
        body = DroneBody(client, (0, 0, 1), yaw=math.pi / 2)
        mass, inertia = body.dynamics_info()
        assert mass == pytest.approx(0.027)
        np.testing.assert_allclose(inertia, (1.4e-5, 1.4e-5, 2.17e-5))
        st = body.state()
        np.testing.assert_allclose(st.rotation[:, 0], [0, 1, 0], atol=1e-12)
    finally:
        pb.disconnect(physicsClientId=client)
