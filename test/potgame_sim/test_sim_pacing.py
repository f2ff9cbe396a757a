"""Sim-time pacing against wall time (no ROS)."""

import pytest

from potgame_sim.pacing import Pacer

DT = 1.0 / 240.0


def test_as_fast_as_possible():
    pacer = Pacer(DT, 0.0, max_steps=12)
    assert pacer.due(0.0, 0.0) == 12 and pacer.due(0.0, 100.0) == 12


@pytest.mark.parametrize("rtf", [0.5, 1.0, 3.0])
def test_follows_the_real_time_factor(rtf):
    pacer = Pacer(DT, rtf, max_steps=1000)
    sim = 0.0
    for k in range(401):                      # 2 s of wall time in 5 ms ticks
        wall = 10.0 + 0.005 * k
        sim += pacer.due(wall, sim) * DT
    assert sim == pytest.approx(rtf * 2.0, abs=DT)
    assert pacer.slips == 0


def test_slipping_reanchors_instead_of_bursting():
    pacer = Pacer(DT, 1.0, max_steps=5)
    sim = 0.0
    assert pacer.due(0.0, sim) == 0
    n = pacer.due(1.0, sim)                   # 1 s late: capped, not 240 steps
    assert n == 5 and pacer.slips == 1
    sim += n * DT
    assert pacer.due(1.0, sim) == 0           # back on schedule from here
    assert pacer.due(1.0 + 2 * DT, sim) == 2


def test_rejects_bad_arguments():
    with pytest.raises(ValueError):
        Pacer(DT, -1.0, 5)
    with pytest.raises(ValueError):
        Pacer(DT, 1.0, 0)
