"""The planner's escape check and evasion (receding/escape.py), fourth round of issue 9:
the trapped evasion's robust choice and the people's velocity estimate."""
import math

import numpy as np

from potgame_planner.estimation import HumanEstimator, PoseSample, yaw_to_quaternion
from potgame_planner.receding import PlannerConfig, RecedingPlanner
from potgame_planner.receding import escape
from potgame_planner.receding.safety_filter import (Person, choose_evasion, person_hypotheses,
                                                    rigid_paths)
from walker_scenes import FailingSolver, one_walker

RADIUS = math.sqrt(0.4)
DRONES = {"cf1": np.array([0.0, -0.25, 1.0]), "cf2": np.array([0.0, 0.25, 1.0])}
GOALS = {"cf1": np.array([3.0, -0.25, 1.0]), "cf2": np.array([3.0, 0.25, 1.0])}
FLYING = {n: np.array([1.2, 0.0, 0.0]) for n in DRONES}     # on their way to the goals (+x)


def _worst_clearance(velocity, people, window_s=3.0, dt=0.1):
    """Smallest drone-centre to keep-out distance (m) of one candidate over the window."""
    times = np.arange(0.0, window_s + 1e-9, dt)
    p = np.array([DRONES[n] for n in DRONES])
    v0 = np.array([FLYING[n] for n in DRONES])
    pos = rigid_paths(p, v0, np.asarray(velocity, float)[None, :], times, 3.0)[0]  # (D, J, 3)
    worst = math.inf
    for q in people:
        hp = q.position[None, :] + times[:, None] * q.velocity[None, :]           # (J, 2)
        d = np.hypot(pos[:, :, 0] - hp[None, :, 0], pos[:, :, 1] - hp[None, :, 1]) - q.radius
        worst = min(worst, float(d.min()))
    return worst


def test_a_trapped_evasion_steps_off_a_faster_walkers_line_with_robust():
    """A walker 1.8 m behind the pair at 1.45 m/s, faster than the drones fly:
    running on toward the goals (+x) stays clear for the 3 s window if the
    walker keeps their speed, but a walker speeding up to 1.5 m/s (a hypothesis of
    the escape check) catches the pair within it.  When no candidate passes
    the escape check (``accept`` says no to all), the evasion used to fly the
    one closest to the goals (straight on, ahead of the walker); with
    ``robust`` it flies the safe candidate with the most clearance under every
    hypothesis, which steps off the walker's line and keeps 0.2 m more."""
    v = np.array([1.45, 0.0])
    r = RADIUS + 0.25
    walker = [Person(np.array([-1.8, 0.0]), v, r), Person(np.array([-1.8, 0.0]), np.zeros(2), r)]
    hyps = [(0, Person(np.array([-1.8, 0.0]), w, r)) for w in person_hypotheses(v, 135, 1.5, 0.15)]
    args = (DRONES, FLYING, GOALS, walker, 1.2, 3.0, 3.0, 0.1, None, hyps)
    plain = choose_evasion(*args, accept=lambda c: False)
    robust = choose_evasion(*args, accept=lambda c: False, robust=True)
    assert plain.safe and robust.safe
    assert plain.velocity[0] > 1.1 and abs(plain.velocity[1]) < 1e-9      # straight on
    assert abs(robust.velocity[1]) > 0.5                                    # off the line
    everyone = walker + [q for _, q in hyps]
    assert _worst_clearance(robust.velocity, everyone) > \
        _worst_clearance(plain.velocity, everyone) + 0.2
    # an accepted candidate still wins over the robust rule
    first = choose_evasion(*args, accept=lambda c: True, robust=True)
    assert np.allclose(first.velocity, plain.velocity)


def test_the_evasion_gives_the_hypotheses_and_robust_to_its_choice(rod_two_humans, monkeypatch):
    """With ``evasion_trapped_robust`` the checked evasion's choice gets the
    escape check's hypotheses (else it has none to be robust against)."""
    spec = one_walker(rod_two_humans, (1.5, 0.0), math.pi)          # head-on, 1 m/s
    calls = []
    orig = escape.choose_evasion

    def spy(*args, **kwargs):
        accept = args[11] if len(args) > 11 else kwargs.get("accept")
        if accept is not None:              # the evasion's choice (not the escape check)
            hyps = args[9] if len(args) > 9 else kwargs.get("hypotheses", ())
            calls.append((kwargs.get("robust"), len(hyps)))
        return orig(*args, **kwargs)
    monkeypatch.setattr(escape, "choose_evasion", spy)
    for robust in (False, True):
        pl = RecedingPlanner(spec, PlannerConfig(evasion_trapped_robust=robust, certify=False,
                                                 human_filter_tau_s=1e-3), solver=FailingSolver())
        for i in range(3):
            t = 0.1 * i
            drones = {a.name: PoseSample(t, np.array(a.x0[:3], float),
                                         yaw_to_quaternion(a.x0[5])) for a in spec.drones}
            p = np.array([1.5 - 1.0 * t, 0.0, 1.0])
            res = pl.update(t, drones, {"h1": PoseSample(t, p, yaw_to_quaternion(math.pi))})
        assert res.mode == "evade"
    plain = [c for c in calls if not c[0]]
    robust = [c for c in calls if c[0]]
    assert plain and all(n == 0 for _, n in plain)
    assert any(n > 0 for _, n in robust)      # (none in the first cycle: standing)


def test_the_default_estimate_sees_a_turn_within_one_cycle():
    """A person walking at 1.4 m/s turns by 90 deg; the planner samples their
    pose once per cycle (0.1 s).  The evasion and the escape check predict
    from the filtered velocity: with the old 0.15 s filter the heading was
    still 44 deg off one cycle after the turn (and 19 deg after two), which at
    1.4 m/s is 0.1-0.2 s of a wrong prediction on top of the cycle and its
    latency (the grazes of the third round).  The default filter (0.05 s)
    is within 10 deg after one cycle."""
    cfg = PlannerConfig()
    est = HumanEstimator(cfg.human_filter_tau_s, cfg.human_min_speed_mps)
    p = np.zeros(3)
    for k in range(11):                     # east for 1 s
        est.update(PoseSample(0.1 * k, p.copy(), yaw_to_quaternion(0.0)))
        p[0] += 0.14
    p[0] -= 0.14
    p[1] += 0.14                            # then north
    est.update(PoseSample(1.1, p.copy(), yaw_to_quaternion(math.pi / 2)))
    heading = math.degrees(math.atan2(est.velocity[1], est.velocity[0]))
    assert abs(heading - 90.0) < 10.0, heading


def _unescapable(rod_two_humans, monkeypatch, plan_entry_s, evasion_entry_s):
    """A planner whose escape check finds no escape 0.3 s along the plan (its best
    escape enters a keep-out ``plan_entry_s`` after that) and whose evasion now is
    not safe either (enters after ``evasion_entry_s``)."""
    spec = one_walker(rod_two_humans, (-0.8, -1.8), math.pi / 2)
    pl = RecedingPlanner(spec, PlannerConfig(evasive_fallback=True, escape_check_s=0.3,
                                             certify=False), solver=FailingSolver())
    v = np.array([1.0, 0.0, 0.0])
    later = escape.Evasion(v, -0.3, False, plan_entry_s)
    monkeypatch.setattr(pl, "_escapable_along",
                        lambda plan, now, x0, detail=False: (False, later, now + 0.3))
    monkeypatch.setattr(pl, "_evasion", lambda now, x0: (
        "the evasive plan", escape.Evasion(v, -0.2, False, evasion_entry_s)))
    return pl


def test_with_no_escape_either_way_the_later_keep_out_entry_wins(rod_two_humans, monkeypatch):
    """Seen in a campaign episode (two people closing on the pair from both sides):
    the solved plan flew on for 0.3 s and then had no way out that stayed clear
    for more than 0.4 s, while evading at once stayed clear for 2.7 s; the planner
    kept the plan (it only evaded for a fully safe evasion) and the pair was
    caught.  Now the evasion that stays clear longer is flown; a plan that holds
    out as long or longer is kept."""
    pl = _unescapable(rod_two_humans, monkeypatch, plan_entry_s=0.4, evasion_entry_s=2.7)
    assert pl._refuse_without_escape(1.0, None, {}) is True
    assert pl._active == "the evasive plan" and pl._mode == "evade"
    assert "keep-out entered after 2.70 s" in pl._reason
    assert pl.status()["no_escape_refused"] == 1
    pl = _unescapable(rod_two_humans, monkeypatch, plan_entry_s=0.4, evasion_entry_s=0.7)
    assert pl._refuse_without_escape(1.0, None, {}) is False      # 0.3 + 0.4 s: not later
    assert pl.status()["no_escape_kept"] == 1
