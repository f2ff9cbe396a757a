"""Agents with a fixed trajectory (pinned inputs: exogenous people) in the decomposition.

Properties: a pinned person near two drone groups that cannot meet each
other joins neither to the other (two components, each with its own copy of
the person as data), and the component-wise solution equals the joint
solution to solver tolerance, with the person's keep-out active in both
groups; unpinned (a player), the same person merges the groups into one
component; a row between pinned people only is a constant in no OCP: when
their predictions cross it makes the joint OCP infeasible whatever the
drones do, while the decomposition plans the drones.
"""
import math

import numpy as np
import pytest

from potgame_planner import CylinderClearance, PotentialOCP, SolverSettings
from potgame_planner.decomposition import DecomposedOCP
from potgame_planner.initial_guess import hold_guess
from potgame_planner.reachability import interaction_graph
from potgame_planner.scenario import parse_scenario

_U = {"u_min": [-1.2, -1.2, -1.2, -1.0, -1.0, -1.0], "u_max": [1.2, 1.2, 1.2, 1.0, 1.0, 1.0]}
RADIUS = 0.6324555320


def _scene(second_person=False):
    """Group A (a0, a1) west of the walkway x = 0, group B (b0, b1) east, each
    heading across it; person p walks north along it at 1 m/s.

    Reach over T = 5 (0.5 s): drones 0.6 m, the person 0.5 m.  The groups
    are 1.8 m apart (drone-drone rows need 0.3 + 1.2 m: pruned); each is
    0.7-0.9 m from the person (keep-out 0.632 m: kept).  ``second_person``:
    q walks south along the same walkway, head-on into p (their 0.3 m row
    cannot hold within the horizon if both keep walking).
    """
    def drone(name, x, y, gx):
        return {"name": name, "dynamics": "integrator", "dim": 6, "x0": [x, y, 1.0, 0, 0, 0],
                "goal": [gx, y, 1.0, 0, 0, 0], **_U}

    def person(name, y, heading):
        return {"name": name, "dynamics": "human", "height": 1.0,
                "x0": [0.0, y, 1.0, heading], "goal": [0.0, -y, 1.0, heading],
                "Q": [0.1, 0.1, 0, 0], "R": [1, 1], "Qf": [1, 1, 0, 0],
                "u_min": [0.0, -2.0], "u_max": [1.5, 2.0]}
    agents = [drone("a0", -0.9, 0.2, 2.0), drone("a1", -0.9, 0.7, 2.0),
              drone("b0", 0.9, 0.2, -2.0), drone("b1", 0.9, 0.7, -2.0),
              person("p", -0.2, math.pi / 2)]
    people = ["p"]
    if second_person:
        agents.append(person("q", 0.5, -math.pi / 2))
        people.append("q")
    drones = ["a0", "a1", "b0", "b1"]
    cons = [{"type": "fixed_distance", "agents": ["a0", "a1"], "distance": 0.5},
            {"type": "fixed_distance", "agents": ["b0", "b1"], "distance": 0.5},
            {"type": "min_distance", "agents": drones, "distance": 0.3, "dims": [0, 1, 2]},
            {"type": "cylinder_clearance", "agents": drones, "around": people,
             "radius": RADIUS, "height": 2.0},
            {"type": "max_speed", "agents": drones, "speed": 1.2, "dims": [0, 1, 2]}]
    if second_person:
        cons.append({"type": "min_distance", "agents": people, "distance": 0.3,
                     "dims": [0, 1]})
    spec = parse_scenario({"name": "fixed", "dt": 0.1, "horizon": 5, "agents": agents,
                           "constraints": cons, "solver": {"backend": "ipopt"}})
    game = spec.game()
    x0 = {a.name: np.asarray(a.x0, float) for a in spec.agents}
    goals = {a.name: np.asarray(a.goal, float) for a in spec.agents}
    return game, x0, goals


def _pinned(names, speed=1.0):
    """The exogenous model's box: speed and turn rate fixed (lo == hi)."""
    return {n: (np.array([speed, 0.0]), np.array([speed, 0.0])) for n in names}


SETTINGS = dict(backend="ipopt", tol=1e-10, max_iter=500)


def test_a_pinned_person_touching_two_groups_copies_into_both_and_equals_the_joint_solve():
    game, x0, goals = _scene()
    pinned = _pinned(["p"])
    graph = interaction_graph(game, x0, pinned)
    assert [(c.agents, c.fixed) for c in graph.components] == \
        [(("a0", "a1"), ("p",)), (("b0", "b1"), ("p",))]
    assert graph.fixed == ("p",)
    for comp in graph.components:     # each group keeps its rows against the person
        kept = {game.constraints[i].label() for i in comp.constraints}
        assert {c.label() for c in game.constraints if isinstance(c, CylinderClearance)
                and c.a in comp.agents} <= kept
    settings = SolverSettings(**SETTINGS)
    # the receding planner's cold guess (everyone where they are), for both
    guess = hold_guess(game, x0)
    joint = PotentialOCP(game, settings).solve(x0, goals, guess, input_bounds=pinned)
    dec = DecomposedOCP(game, SolverSettings(**SETTINGS)).solve(x0, goals, guess,
                                                                input_bounds=pinned)
    assert joint.status == dec.status == "solved"
    for n in game.names:
        np.testing.assert_allclose(dec.states[n], joint.states[n], atol=1e-6, err_msg=n)
        np.testing.assert_allclose(dec.inputs[n], joint.inputs[n], atol=1e-5, err_msg=n)
        assert dec.costs[n] == pytest.approx(joint.costs[n], rel=1e-6, abs=1e-8), n
    assert dec.objective == pytest.approx(joint.objective, rel=1e-6)
    # the person is what shapes both groups' plans: a keep-out row of each is active
    for group in (("a0", "a1"), ("b0", "b1")):
        closest = min(dec.min_distances[c.label()] for c in game.constraints
                      if isinstance(c, CylinderClearance) and c.a in group)
        assert closest == pytest.approx(RADIUS, abs=1e-5), group


def test_the_same_person_as_a_player_merges_the_groups():
    game, x0, goals = _scene()
    bounded = {"p": (np.array([1.0, 0.0]), np.array([1.1, 0.0]))}   # speed is a decision
    graph = interaction_graph(game, x0, bounded)
    assert [c.agents for c in graph.components] == [("a0", "a1", "b0", "b1", "p")]
    assert graph.fixed == () and graph.components[0].fixed == ()


def test_rows_between_pinned_people_are_constants_in_no_ocp():
    game, x0, goals = _scene(second_person=True)
    pinned = _pinned(["p", "q"])
    graph = interaction_graph(game, x0, pinned)
    row = next(i for i, c in enumerate(game.constraints) if set(c.agents) == {"p", "q"})
    assert graph.constant == (row,)
    assert all(row not in c.constraints for c in graph.components)
    assert graph.fixed == ("p", "q")
    settings = SolverSettings(**SETTINGS)
    guess = hold_guess(game, x0)
    # walking head-on, their predictions cross: no decision can keep that row
    joint = PotentialOCP(game, settings).solve(x0, goals, guess, input_bounds=pinned)
    assert joint.status != "solved"
    dec = DecomposedOCP(game, SolverSettings(**SETTINGS)).solve(x0, goals, guess,
                                                                input_bounds=pinned)
    assert dec.status == "solved"
    assert dec.min_distances[game.constraints[row].label()] < 0.3
    # ... and the drones' plans are those of the game without that row
    game_without = type(game)(game.agents, tuple(c for i, c in enumerate(game.constraints)
                                                 if i != row), dt=game.dt, horizon=game.horizon)
    ref = PotentialOCP(game_without, settings).solve(x0, goals, guess, input_bounds=pinned)
    assert ref.status == "solved"
    for n in ("a0", "a1", "b0", "b1"):
        np.testing.assert_allclose(dec.states[n], ref.states[n], atol=1e-6, err_msg=n)
