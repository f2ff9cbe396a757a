"""RViz markers of a swarm: every drone (sphere and name) and every rod, one marker each."""
from pathlib import Path

import numpy as np

from potgame_planner.estimation import PoseSample, yaw_to_quaternion
from potgame_planner.receding import PlannerConfig, RecedingPlanner
from potgame_planner.ros.markers import planner_markers
from potgame_planner.scenario import load_scenario

SWARM = Path(__file__).resolve().parents[2] / "config" / "scenarios" / "swarm_sixteen.yaml"


def test_every_drone_and_every_rod_of_a_swarm_has_a_marker():
    spec = load_scenario(SWARM)
    # the planner's rods come from the scenario: every fixed_distance drone pair
    planner = RecedingPlanner(spec, PlannerConfig(backend="ipopt", fallback_backend="",
                                                  certify=False, max_solve_time_s=0.0),
                              solver=object())
    rods = [d for d, _ in planner.rods]
    assert sorted(map(sorted, rods)) == sorted(sorted(r.drones) for r in spec.rods)
    assert len(rods) == 4
    poses = {a.name: PoseSample(0.0, np.asarray(a.x0[:3]), yaw_to_quaternion(0.0))
             for a in spec.drones}
    people = {a.name: PoseSample(0.0, np.asarray(a.x0[:3]), yaw_to_quaternion(a.x0[3]))
              for a in spec.people}
    out = planner_markers(0.0, poses, people, None, rods, {h: 0.63 for h in people}, 0.15,
                          {h: 1.0 for h in people})
    by_ns = {}
    for m in out.markers:
        by_ns.setdefault(m.ns, []).append(m)
    assert len(by_ns["drones"]) == len(by_ns["drone_labels"]) == len(spec.drones) == 16
    assert sorted(m.text for m in by_ns["drone_labels"]) == sorted(poses)
    assert len({m.id for m in by_ns["rod"]}) == len(by_ns["rod"]) == len(rods)
    for m, (a, b) in zip(sorted(by_ns["rod"], key=lambda m: m.id), rods):
        ends = np.array([[p.x, p.y, p.z] for p in m.points])
        np.testing.assert_allclose(ends, [poses[a].position, poses[b].position])
