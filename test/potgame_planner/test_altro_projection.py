"""ALTRO's solution polishing (``altro/projection.py``), tested on its own.

The AL solution is captured by switching the projection off inside one
solve; each test then projects that same point with different passes and
checks properties: feasibility reached, never worse than the start, the
result still a rollout of the dynamics.
"""
import copy

import numpy as np
import pytest

from potgame_planner import PotentialOCP
from potgame_planner.altro import auglag, projection


@pytest.fixture(scope="module")
def al_point(four_unicycles, tmp_path_factory):
    """``(solver, snapshot)``: the four-unicycle game's AL solution before polishing."""
    s = copy.deepcopy(four_unicycles.solver)
    s.backend, s.altro_cache_dir = "altro", str(tmp_path_factory.mktemp("altro_proj"))
    s.altro_constraint_tol = 1e-2      # stop the AL loop early: a point to polish
    s.validate()
    ocp = PotentialOCP(four_unicycles.game(), s)
    solver = ocp.backend
    real = auglag.project
    auglag.project = lambda slv, tol, **kw: (0, slv.violation())     # no polishing
    try:
        ocp.solve(four_unicycles.x0, four_unicycles.goals)
    finally:
        auglag.project = real
    ws = solver.ws
    names = ("X", "U", "Lam", "LamT", "Mu", "MuT", "C", "CT", "S", "ST", "W")
    return solver, {k: getattr(ws, k).copy() for k in names}


def _restore(solver, snap):
    for k, v in snap.items():
        getattr(solver.ws, k)[...] = v
    return solver


def _dynamics_residual(solver):
    ws, f = solver.ws, solver.prob.f
    return max(float(np.max(np.abs(np.asarray(f(ws.X[:, k], ws.U[:, k])).ravel()
                                   - ws.X[:, k + 1]))) for k in range(solver.prob.T))


def test_the_al_point_needs_polishing(al_point):
    solver, snap = al_point
    _restore(solver, snap)
    assert solver.violation() > 1e-8       # otherwise the tests below test nothing


@pytest.mark.parametrize("passes", [
    {},                                          # pass 1, then the rescue if needed
    {"max_steps": 0},                            # the rescue pass alone
    {"rescue_steps": 0},                         # ALTRO's pass alone
])
def test_each_pass_reaches_the_tolerance_and_keeps_a_rollout(al_point, passes):
    solver, snap = al_point
    _restore(solver, snap)
    start = solver.violation()
    steps, viol = projection.project(solver, 1e-8, **passes)
    assert viol <= 1e-8 < start and steps >= 1
    assert solver.violation() == pytest.approx(viol)         # workspace holds that point
    assert _dynamics_residual(solver) <= 1e-10              # every step is a rollout
    # the multipliers and penalties of the AL solution are left as they were
    assert np.array_equal(solver.ws.Lam, snap["Lam"]) and np.array_equal(solver.ws.Mu, snap["Mu"])


def test_no_pass_returns_the_start_and_a_failed_pass_never_makes_it_worse(al_point):
    solver, snap = al_point
    _restore(solver, snap)
    start = solver.violation()
    steps, viol = projection.project(solver, 1e-8, max_steps=0, rescue_steps=0)
    assert steps == 0 and viol == pytest.approx(start)
    assert np.array_equal(solver.ws.X, snap["X"])
    _restore(solver, snap)
    # a negative tolerance cannot be met: both passes run to their caps
    steps, viol = projection.project(solver, -1.0, max_steps=1, rescue_steps=1)
    assert steps == 2 and viol <= start


def test_no_step_starts_after_the_deadline(al_point):
    import time
    solver, snap = al_point
    _restore(solver, snap)
    start = solver.violation()
    steps, viol = projection.project(solver, 1e-8, deadline=time.perf_counter() - 1.0)
    assert steps == 0 and viol == pytest.approx(start)


def test_rescue_pass_solves_a_degenerate_receding_instance(rod_two_humans, monkeypatch):
    """A recorded closed-loop solve on which ALTRO's pass alone fails (see the JSON)."""
    import json
    from pathlib import Path

    from potgame_planner.receding import PlannerConfig, build_problem

    data = json.loads((Path(__file__).parent / "data" / "degenerate_projection.json")
                      .read_text())
    arr = lambda d: {k: np.asarray(v, float) for k, v in d.items()}       # noqa: E731
    # the problem as recorded (the planner's defaults of the time)
    prob = build_problem(rod_two_humans, PlannerConfig(solver_process=False,
                                                       keepout_margin_m=0.15,
                                                       human_lookahead_s=4.0))
    ocp = PotentialOCP(prob.game, prob.settings)
    request = dict(initial=(arr(data["initial_states"]), arr(data["initial_inputs"])),
                   input_bounds={k: (np.asarray(lo, float), np.asarray(hi, float))
                                 for k, (lo, hi) in data["input_bounds"].items()})
    x0, goals = arr(data["x0"]), arr(data["goals"])
    real = projection.project
    monkeypatch.setattr(auglag, "project",
                        lambda s, tol, **kw: real(s, tol, rescue_steps=0, **kw))
    first = ocp.solve(x0, goals, **request)
    assert first.status == "projection_failed", (
        "pass 1 alone now solves this instance: record a new degenerate one "
        "(the test would no longer exercise the rescue pass)")
    monkeypatch.setattr(auglag, "project", real)
    sol = ocp.solve(x0, goals, **request)
    assert sol.status == "solved" and sol.max_violation <= prob.settings.feasibility_tol
    for k in range(1, prob.game.horizon + 1):                  # the rod holds
        d = np.linalg.norm(sol.states["cf1"][k, :3] - sol.states["cf2"][k, :3])
        assert abs(d - 0.5) <= 1e-4
