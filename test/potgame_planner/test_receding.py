"""The receding-horizon planner's cycle: warm starts, fallbacks, stale and invalid inputs."""
import math

import numpy as np
import pytest

from potgame_planner.estimation import PoseSample, yaw_to_quaternion
from potgame_planner.receding import PlannerConfig, RecedingPlanner, SolveOutcome

# the tail/hover fallback, as without people (the evasion: test_receding_safety.py)
NO_EVASION = PlannerConfig(evasive_fallback=False)


def _poses(spec, t, human_offset=None, drone_offset=None, speed=1.0):
    """Drones hovering at their starts; humans walking along their scenario lines."""
    drones, humans = {}, {}
    for a in spec.agents:
        if a.dynamics == "integrator":
            p = np.array(a.x0[:3], float) + (0 if drone_offset is None else drone_offset)
            drones[a.name] = PoseSample(t, p, yaw_to_quaternion(a.x0[5]))
        else:
            th = a.x0[3]
            p = np.array([a.x0[0] + speed * t * math.cos(th), a.x0[1] + speed * t * math.sin(th),
                          a.x0[2]])
            if human_offset is not None and a.name in human_offset:
                p = np.asarray(human_offset[a.name], float)
            humans[a.name] = PoseSample(t, p, yaw_to_quaternion(th))
    return drones, humans


class FakeSolver:
    """Scripted outcomes: "ok" = a plan flying +x at 0.5 m/s, anything else = that failure.

    Like the real :class:`~potgame_planner.receding.LocalSolver`, a failed
    solve still carries the solver's last iterate (states and inputs): the
    planner must go by the status, never by the presence of trajectories.
    The failed iterate flies -y, so a test can tell it from a good plan.
    """

    build_time_s = 0.0

    def __init__(self, script):
        self.script = list(script)
        self.requests = []

    def solve(self, req):
        self.requests.append(req)
        what = self.script.pop(0) if self.script else "ok"
        if what != "ok":
            states, inputs = self._trajectories(req, axis=1, speed=-0.5)
            return SolveOutcome(what, "scripted", 7, 0.001, 1.0, states, inputs)
        states, inputs = self._trajectories(req, axis=0, speed=0.5)
        return SolveOutcome("solved", "scripted", 3, 0.001, 0.0, states, inputs)

    @staticmethod
    def _trajectories(req, axis, speed):
        """Drones flying along ``axis`` at ``speed`` (m/s) from x0, humans standing."""
        T = req.initial[1][next(iter(req.initial[1]))].shape[0]
        states, inputs = {}, {}
        for name, x0 in req.x0.items():
            m = req.initial[1][name].shape[1]
            U = np.zeros((T, m))
            if name.startswith("cf"):
                U[:, axis] = speed
                X = np.vstack([x0 + 0.1 * k * U[0] for k in range(T + 1)])
            else:
                X = np.tile(x0, (T + 1, 1))
            states[name], inputs[name] = X, U
        return states, inputs

    def close(self):
        pass


@pytest.fixture(scope="module")
def real_planner_factory(rod_two_humans):
    def make(**kw):
        # this module tests the tail/hover fallback; the evasive fallback (the
        # default when people are present) is tested in test_receding_safety.py
        kw.setdefault("evasive_fallback", False)
        return RecedingPlanner(rod_two_humans, PlannerConfig(**kw))
    return make


def test_plans_from_measured_state_and_follows_it(rod_two_humans, real_planner_factory):
    pl = real_planner_factory()
    assert pl.mode == "idle" and pl.setpoint(0.0) == {}
    for k in range(4):
        t = 0.1 * k
        r = pl.update(t, *_poses(rod_two_humans, t))
        assert r.status == "solved" and r.mode == "plan", r.reason
    plan = pl.active_plan
    assert plan.t0 == pytest.approx(0.3)
    for name in pl.drones:
        assert np.allclose(plan.states[name][0, :3], rod_two_humans.agent(name).x0[:3])
    # predicted humans keep walking (bounded model): speed in [v_est, v_est + tol]
    v = np.linalg.norm(np.diff(plan.states["h1"][:, :2], axis=0), axis=1) / pl.dt
    assert np.all(v >= 1.0 - 1e-3) and np.all(v <= 1.1 + 1e-3)
    # the rod constraint holds on the plan; setpoints stay on the plan
    d = np.linalg.norm(plan.states["cf1"][1:, :3] - plan.states["cf2"][1:, :3], axis=1)
    assert np.allclose(d, 0.5, atol=1e-4)
    sps = pl.setpoint(0.35)
    assert set(sps) == {"cf1", "cf2"}
    assert np.allclose(sps["cf1"].position,
                       0.5 * (plan.states["cf1"][0, :3] + plan.states["cf1"][1, :3]))
    status = pl.status()
    assert status["mode"] == "plan" and status["cycles"] == 4 and status["solved"] == 4


def test_warm_start_is_the_previous_plan_shifted(rod_two_humans):
    fake = FakeSolver([])
    pl = RecedingPlanner(rod_two_humans, PlannerConfig(), solver=fake)
    d0, h0 = _poses(rod_two_humans, 0.0)
    pl.update(0.0, d0, h0)
    first = pl.active_plan
    d1, h1 = _poses(rod_two_humans, 0.2)
    pl.update(0.2, d1, h1)
    guess_states, guess_inputs = fake.requests[1].initial
    # two steps elapsed: states 2.. of the first plan, then two steps rolled out
    # through the model with the last input; state 0 = new x0
    X, U = first.states["cf1"], first.inputs["cf1"]
    dt = pl.dt
    assert np.allclose(guess_states["cf1"][0], fake.requests[1].x0["cf1"])
    assert np.allclose(guess_states["cf1"][1:4], X[3:])
    assert np.allclose(guess_states["cf1"][4], X[-1] + dt * U[-1])
    assert np.allclose(guess_states["cf1"][5], X[-1] + 2 * dt * U[-1])
    assert np.allclose(guess_inputs["cf1"], U[0])   # the fake's plans have constant inputs
    # without warm starts: the standing-still guess
    fake2 = FakeSolver([])
    pl2 = RecedingPlanner(rod_two_humans, PlannerConfig(warm_start=False), solver=fake2)
    pl2.update(0.0, d0, h0)
    pl2.update(0.2, d1, h1)
    assert np.allclose(fake2.requests[1].initial[1]["cf1"], 0.0)


def test_fallback_tail_then_hover_then_recovery(rod_two_humans):
    fake = FakeSolver(["ok", "infeasible", "max_iter", "timeout", "infeasible", "infeasible",
                       "infeasible", "ok"])
    pl = RecedingPlanner(rod_two_humans, NO_EVASION, solver=fake)
    r = pl.update(0.0, *_poses(rod_two_humans, 0.0))
    assert r.mode == "plan"
    good = pl.active_plan
    modes = []
    for k in range(1, 7):
        t = 0.1 * k
        r = pl.update(t, *_poses(rod_two_humans, t))
        modes.append(r.mode)
        assert not r.solved and "solver:" in r.reason
        sps = pl.setpoint(t)
        if r.mode == "tail":        # the last good plan, time-indexed
            assert np.allclose(sps["cf1"].position, good.states["cf1"][k, :3])
    # the good plan covers 0.0 .. 0.5 s: tail for 0.1 .. 0.4, hover from 0.5 on
    assert modes == ["tail", "tail", "tail", "tail", "hover", "hover"]
    hold = pl.setpoint(0.65)
    for name in pl.drones:
        assert np.allclose(hold[name].position, good.states[name][-1, :3])
        assert np.allclose(hold[name].velocity, 0) and np.allclose(hold[name].acceleration, 0)
    assert pl.status()["fallbacks"] == 6
    assert pl.status()["failures_by_status"] == {"infeasible": 4, "max_iter": 1, "timeout": 1}
    r = pl.update(0.7, *_poses(rod_two_humans, 0.7))
    assert r.mode == "plan" and r.solved and r.reason == ""
    assert pl.setpoint(0.7)["cf1"].velocity[0] == pytest.approx(0.5)


def test_tail_runs_out_between_cycles(rod_two_humans):
    pl = RecedingPlanner(rod_two_humans, NO_EVASION, solver=FakeSolver(["ok", "infeasible"]))
    pl.update(0.0, *_poses(rod_two_humans, 0.0))
    assert pl.update(0.1, *_poses(rod_two_humans, 0.1)).mode == "tail"
    assert pl.setpoint(0.45)["cf1"].velocity[0] == pytest.approx(0.5)
    pl.setpoint(0.55)               # no cycle ran: the plan ended, the stream hovers
    assert pl.mode == "hover"


def test_infeasible_start_is_a_failure_and_holds_position(rod_two_humans, real_planner_factory):
    pl = real_planner_factory()
    cf1 = np.array(rod_two_humans.agent("cf1").x0[:3])
    inside = {"h1": cf1 + [0.3, 0.0, 0.0]}          # 0.3 m < sqrt(0.4) m
    r = pl.update(0.0, *_poses(rod_two_humans, 0.0, human_offset=inside))
    assert r.status == "infeasible_start" and not r.solved
    assert r.mode == "hover"
    assert "cf1" in r.reason and "h1" in r.reason and "keep-out" in r.reason
    sps = pl.setpoint(0.05)
    assert np.allclose(sps["cf1"].position, cf1) and np.allclose(sps["cf1"].velocity, 0)
    assert pl.status()["infeasible_starts"] == 1
    # the human walks away: planning resumes
    r = pl.update(0.1, *_poses(rod_two_humans, 0.1))
    assert r.mode == "plan", r.reason


def test_stale_missing_and_rejected_inputs_fall_back_and_recover(rod_two_humans):
    pl = RecedingPlanner(rod_two_humans, PlannerConfig(pose_timeout_s=0.3),
                         solver=FakeSolver([]))
    d, h = _poses(rod_two_humans, 0.0)
    assert pl.update(0.0, d, h).mode == "plan"
    # h2 not updated for 0.4 s: stale
    d, h = _poses(rod_two_humans, 0.4)
    h["h2"] = _poses(rod_two_humans, 0.0)[1]["h2"]
    r = pl.update(0.4, d, h)
    assert r.stale == ["h2"] and r.status == "skipped" and r.mode == "tail"
    assert "stale" in r.reason and "h2" in r.reason
    # cf2 never received
    d, h = _poses(rod_two_humans, 0.45)
    del d["cf2"]
    r = pl.update(0.45, d, h)
    assert "cf2" in r.stale and r.mode == "tail"
    # the caller rejected cf1's latest message (NaN): invalid at once
    d, h = _poses(rod_two_humans, 0.5)
    r = pl.update(0.5, d, h, rejected={"cf1": "pose.position is not finite"})
    assert r.invalid == {"cf1": "pose.position is not finite"} and r.mode == "hover"
    # a sample that is itself bad, and one from the future
    d, h = _poses(rod_two_humans, 0.6)
    d["cf2"] = PoseSample(0.6, [np.nan, 0, 1], [0, 0, 0, 1])
    h["h1"] = PoseSample(5.0, h["h1"].position, h["h1"].orientation)
    r = pl.update(0.6, d, h)
    assert set(r.invalid) == {"cf2", "h1"} and "future" in r.invalid["h1"]
    st = pl.status()
    assert st["stale_cycles"] == 2 and st["invalid_cycles"] == 2 and st["solves"] == 1
    # good inputs again: planning resumes
    r = pl.update(0.7, *_poses(rod_two_humans, 0.7))
    assert r.mode == "plan" and r.stale == [] and r.invalid == {}


def test_idle_until_drone_poses_arrive(rod_two_humans):
    pl = RecedingPlanner(rod_two_humans, PlannerConfig(), solver=FakeSolver([]))
    r = pl.update(0.0, {}, {})
    assert r.mode == "idle" and pl.setpoint(0.0) == {}
    d, h = _poses(rod_two_humans, 0.1)
    r = pl.update(0.1, d, {})                       # drones seen, humans missing
    assert r.mode == "hover" and set(r.stale) == {"h1", "h2"}
    assert np.allclose(pl.setpoint(0.1)["cf2"].position, rod_two_humans.agent("cf2").x0[:3])


def test_deadline_misses_counted_and_late_plans_still_used(rod_two_humans):
    class Slow(FakeSolver):
        def solve(self, req):
            import time
            time.sleep(0.15)
            return super().solve(req)
    pl = RecedingPlanner(rod_two_humans, PlannerConfig(period_s=0.1), solver=Slow([]))
    r = pl.update(0.0, *_poses(rod_two_humans, 0.0))
    assert r.deadline_miss and r.cycle_time_s > 0.1
    assert r.mode == "plan" and r.solved          # late (< horizon) but adopted
    assert pl.status()["deadline_misses"] == 1


def test_failed_solve_with_states_is_never_adopted(rod_two_humans):
    # a first cycle that fails: its iterate (flying -y) is not a plan; hover at the poses
    pl = RecedingPlanner(rod_two_humans, NO_EVASION,
                         solver=FakeSolver(["max_iter", "ok", "infeasible"]))
    r = pl.update(0.0, *_poses(rod_two_humans, 0.0))
    assert r.status == "max_iter" and not r.solved and r.mode == "hover"
    assert pl.active_plan is None and r.plan is None
    sp = pl.setpoint(0.05)["cf1"]
    assert np.allclose(sp.position, rod_two_humans.agent("cf1").x0[:3])
    assert np.allclose(sp.velocity, 0.0)
    # a good plan, then a failure carrying states: the good plan's tail is kept
    pl.update(0.1, *_poses(rod_two_humans, 0.1))
    good = pl.active_plan
    r = pl.update(0.2, *_poses(rod_two_humans, 0.2))
    assert r.status == "infeasible" and r.mode == "tail" and not r.solved
    assert pl.active_plan is good and r.plan is good
    v = pl.setpoint(0.25)["cf1"].velocity
    assert v[0] == pytest.approx(0.5) and v[1] == pytest.approx(0.0)
    assert pl.status()["solved"] == 1 and pl.status()["failed_solves"] == 2


def test_local_solver_failures_carry_states(rod_two_humans):
    """What FakeSolver imitates: a failed real solve returns its last iterate."""
    from potgame_planner.initial_guess import hold_guess
    from potgame_planner.receding import LocalSolver, SolveRequest, build_problem
    cfg = PlannerConfig(backend="ipopt", fallback_backend="", max_iter=1)
    prob = build_problem(rod_two_humans, cfg)
    out = LocalSolver(prob, cfg).solve(SolveRequest(
        rod_two_humans.x0, rod_two_humans.goals, hold_guess(prob.game, rod_two_humans.x0)))
    assert out.status != "solved"
    assert out.states is not None and set(out.states) == set(prob.drones + prob.humans)


def test_result_later_than_the_horizon_is_discarded(rod_two_humans):
    class LateSecond(FakeSolver):
        """The second solve succeeds, but only after the whole horizon has passed."""

        def __init__(self, delay_s):
            super().__init__([])
            self.delay_s = delay_s

        def solve(self, req):
            import time
            if len(self.requests) == 1:
                time.sleep(self.delay_s)
            return super().solve(req)

    probe = RecedingPlanner(rod_two_humans, NO_EVASION, solver=FakeSolver([]))
    horizon_s = probe.horizon * probe.dt
    pl = RecedingPlanner(rod_two_humans, NO_EVASION,
                         solver=LateSecond(horizon_s + 0.05))
    pl.update(0.0, *_poses(rod_two_humans, 0.0))
    first = pl.active_plan
    r = pl.update(0.1, *_poses(rod_two_humans, 0.1))
    assert r.cycle_time_s >= horizon_s
    assert r.status == "too_late" and not r.solved and r.mode == "tail"
    assert pl.active_plan is first and "too_late" in r.reason
    st = pl.status()
    assert st["too_late"] == 1 and st["failures_by_status"] == {"too_late": 1}
    # a late result still within the horizon is used (deadline test) -- and the next
    # prompt solve is adopted again
    assert pl.update(0.2, *_poses(rod_two_humans, 0.2)).solved


def test_status_stamp_is_exact_on_wall_clock(rod_two_humans):
    now = 1797341005.43          # wall-clock seconds (use_sim_time false)
    pl = RecedingPlanner(rod_two_humans, PlannerConfig(), solver=FakeSolver([]))
    pl.update(now, *_poses(rod_two_humans, now, speed=0.0))
    assert pl.status()["stamp"] == now


def test_goals_from_config_and_set_goal(rod_two_humans):
    fake = FakeSolver([])
    cfg = PlannerConfig(goals=[1.0, -0.25, 1.5, 0.0, 1.0, 0.25, 1.5, 0.0])
    pl = RecedingPlanner(rod_two_humans, cfg, solver=fake)
    pl.update(0.0, *_poses(rod_two_humans, 0.0))
    assert np.allclose(fake.requests[-1].goals["cf1"], [1.0, -0.25, 1.5, 0, 0, 0])
    # humans keep their scenario goals
    assert np.allclose(fake.requests[-1].goals["h1"][:2], rod_two_humans.agent("h1").goal[:2])
    pl.set_goal("cf2", [0.0, 1.0, 2.0], yaw=0.5)
    pl.update(0.1, *_poses(rod_two_humans, 0.1))
    assert np.allclose(fake.requests[-1].goals["cf2"], [0.0, 1.0, 2.0, 0, 0, 0.5])
    with pytest.raises(ValueError, match="not a planned drone"):
        pl.set_goal("h1", [0, 0, 0])
    with pytest.raises(ValueError, match="finite"):
        pl.set_goal("cf1", [0, np.nan, 0])
    with pytest.raises(Exception, match="goals"):
        RecedingPlanner(rod_two_humans, PlannerConfig(goals=[1.0, 2.0, 3.0, 4.0]),
                        solver=FakeSolver([]))


def test_drone_yaw_is_unwrapped_toward_the_goal_yaw(rod_two_humans):
    fake = FakeSolver([])
    pl = RecedingPlanner(rod_two_humans, PlannerConfig(), solver=fake)
    d, h = _poses(rod_two_humans, 0.0)
    pl.set_goal("cf1", [2.0, -0.25, 1.0], yaw=3.0)
    d["cf1"] = PoseSample(0.0, d["cf1"].position, yaw_to_quaternion(-3.0))
    pl.update(0.0, d, h)
    yaw = fake.requests[-1].x0["cf1"][5]
    assert yaw == pytest.approx(-3.0 + 2 * math.pi)     # 0.28 rad from the goal, not 6


def test_certify_reports_the_nash_gap(rod_two_humans, real_planner_factory):
    pl = real_planner_factory(certify=True)
    r = pl.update(0.0, *_poses(rod_two_humans, 0.0))
    assert r.solved
    # in flight: the plan's certificate comes back after the cycle that adopted it
    for _ in range(200):
        pl.collect_certificates()
        if pl.certificate is not None:
            break
        import time
        time.sleep(0.01)
    cert = pl.status()["certificate"]
    assert cert["plan_stamp"] == 0.0 and cert["certified"] is True, cert
    assert cert["nash_gap"] is not None and abs(cert["nash_gap"]) <= 1e-3
    # bounded humans: only the drones' best responses are meaningful (and computed)
    assert set(pl.solver.certifier.best_response) == {"cf1", "cf2"}
    pl.close()
    plain = real_planner_factory(certify=False)
    r = plain.update(0.0, *_poses(rod_two_humans, 0.0))
    assert r.certificate is None and plain.status()["certificate"] is None
    assert plain.status()["plans_adopted"] == 1 and plain.status()["certification_pending"] == 0


class _Always:
    """A solver that returns the same outcome every time."""

    def __init__(self, outcome):
        self.outcome, self.build_time_s = outcome, 0.0

    def solve(self, req):
        return self.outcome

    def close(self):
        pass


def test_second_attempt_with_the_fallback_backend(rod_two_humans):
    import dataclasses

    from potgame_planner.initial_guess import hold_guess
    from potgame_planner.receding import LocalSolver, SolveRequest, build_problem
    cfg = PlannerConfig(backend="altro", fallback_backend="ipopt")
    prob = build_problem(rod_two_humans, cfg)
    assert prob.fallback_settings.backend == "ipopt"
    # the cycle's time cap is shared: half per attempt
    assert prob.settings.max_wall_time_s == prob.fallback_settings.max_wall_time_s \
        == pytest.approx(cfg.max_solve_time_s / 2)
    alone = build_problem(rod_two_humans, PlannerConfig(backend="ipopt", fallback_backend=""))
    assert alone.settings.max_wall_time_s == pytest.approx(cfg.max_solve_time_s)
    req = SolveRequest(rod_two_humans.x0, rod_two_humans.goals,
                       hold_guess(prob.game, rod_two_humans.x0), None)
    # both backends really receive their half: with a 2 us cycle both attempts time out
    tiny = dataclasses.replace(cfg, max_solve_time_s=2e-6)
    out = LocalSolver(build_problem(rod_two_humans, tiny), tiny).solve(req)
    assert out.attempts == 2 and out.first_status == "timeout" and out.status == "timeout"
    # FATROP cannot stop on time: a capped FATROP planner is refused, naming the field
    for fatrop in (PlannerConfig(backend="fatrop", fallback_backend="ipopt"),
                   PlannerConfig(backend="altro", fallback_backend="fatrop")):
        with pytest.raises(ValueError, match=r"max_wall_time_s .*fatrop backend cannot"):
            build_problem(rod_two_humans, fatrop)
    # a primary that cannot converge (one iteration) and a normal fallback
    prob = dataclasses.replace(prob, settings=dataclasses.replace(prob.settings, max_iter=1))
    solver = LocalSolver(prob, cfg)
    out = solver.solve(req)
    assert out.status == "solved" and out.attempts == 2 and out.backend == "ipopt"
    assert out.solver_status.startswith("altro ")
    assert out.first_status not in (None, "solved")
    # the planner counts why the primary failed
    pl = RecedingPlanner(rod_two_humans, cfg, solver=_Always(out))
    pl.update(0.0, *_poses(rod_two_humans, 0.0))
    status = pl.status()
    assert status["second_attempts"] == 1
    assert status["first_attempt_failures"] == {out.first_status: 1}
    # the default: altro first, IPOPT second; no second attempt with itself
    assert build_problem(rod_two_humans, PlannerConfig()).fallback_settings.backend == "ipopt"
    same = PlannerConfig(backend="ipopt", fallback_backend="ipopt")
    assert build_problem(rod_two_humans, same).fallback_settings is None
    assert build_problem(rod_two_humans,
                         PlannerConfig(fallback_backend="")).fallback_settings is None
