"""``potgame prebuild``: a swarm's component OCPs built before the flight, one per shape."""
import itertools
import subprocess
import sys
from pathlib import Path

import pytest

from potgame_planner.receding import PlannerConfig, PlannerConfigError
from potgame_planner.receding.components import ComponentSolver
from potgame_planner.reachability import Component
from potgame_planner.receding.prebuild import build_shapes, group_shapes, prebuild
from potgame_planner.receding.problem import build_problem
from potgame_planner.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[2]
SWARM = ROOT / "config" / "scenarios" / "swarm_eight.yaml"
DRONES = tuple(f"cf{i}" for i in range(1, 9))
RODS = [("cf1", "cf2"), ("cf3", "cf4")]


def test_one_group_per_count_of_rod_pairs_and_free_drones_up_to_the_limit():
    shapes = group_shapes(DRONES, RODS)
    counts = {(sum(set(r) <= set(g) for r in RODS), len(g)) for g in shapes}
    # r rods (0-2) and f free drones (0-4), not both 0: 14 shapes
    assert len(shapes) == len(counts) == 14
    assert shapes[0] == DRONES and len(shapes[-1]) == 1
    # a group holds a rod's drones both or neither
    assert all(set(r) <= set(g) or not set(r) & set(g) for g in shapes for r in RODS)
    assert all(len(g) <= 3 for g in group_shapes(DRONES, RODS, limit=3))
    assert len(group_shapes(DRONES, RODS, limit=3)) == 5     # (0,1-3), (1,0-1)


def test_prebuild_builds_every_group_the_flight_can_form():
    """After the shapes are built, every union of rigid groups (rod pairs, free
    drones) -- any component the flight can form -- finds its OCP built (IPOPT
    here: no compiler needed); without the size limit that is all 63."""
    spec = load_scenario(SWARM)
    cfg = PlannerConfig(backend="ipopt", fallback_backend="", decompose=True,
                        human_model="exogenous", certify=False)
    problem = build_problem(spec, cfg)
    solver = ComponentSolver(problem)
    records = build_shapes(solver, problem)
    assert len(records) == 14 == solver.built
    assert all(r["path"] == "ipopt" and r["seconds"] > 0 for r in records)
    assert {(r["rods"], r["free"]) for r in records} == {
        (r, f) for r in range(3) for f in range(5) if r or f}
    groups = [("cf1", "cf2"), ("cf3", "cf4"), ("cf5",), ("cf6",), ("cf7",), ("cf8",)]
    for pick in itertools.product([False, True], repeat=len(groups)):
        agents = tuple(d for g, on in zip(groups, pick) if on for d in g)
        if agents:
            comp = solver.primary.with_every_guest(Component(agents, (), ()), problem.humans)
            solver.primary.component_ocp(comp)
    assert solver.built == 14                      # nothing new: every shape was there
    assert len(solver.primary._cache) == 63


@pytest.mark.parametrize("fields, field", [
    (dict(decompose=False, human_model="exogenous"), "decompose"),
    (dict(decompose=True, human_model="bounded"), "human_model")])
def test_prebuild_needs_decompose_with_people_as_data(fields, field):
    with pytest.raises(PlannerConfigError, match=f"^{field}: "):
        prebuild(load_scenario(SWARM), PlannerConfig(backend="ipopt", **fields))


@pytest.mark.parametrize("args, message", [
    (["--set", "human_model=bounded"], "human_model: prebuild needs exogenous"),
    (["--set", "decompose=false"], "decompose: prebuild is for decompose: true"),
    (["--set", "decompose_primary_max_agents=4"], "decompose_primary_max_agents: needs"),
    (["--set", "nope=1"], "planner.nope: unknown parameter"),
    (["--set", "nope"], "--set 'nope': expected FIELD=VALUE"),
    (["--planner-params", str(SWARM)], "expected planner_node.ros__parameters"),
])
def test_bad_prebuild_input_is_one_line_naming_it(args, message):
    out = subprocess.run([sys.executable, "-m", "potgame_planner.cli", "prebuild", str(SWARM),
                          "--planner-params", str(ROOT / "config" / "planner_swarm.yaml"),
                          *args], capture_output=True, text=True, timeout=120)
    assert out.returncode == 2, out.stderr
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], out.stderr


def test_the_planner_builds_every_shape_with_its_fallback_before_the_first_plan():
    """``decompose_build_shapes``: the solver is ready with every shape's OCP of
    both backends (IPOPT first, altro in the VM as fallback: no compiler
    needed), so no cycle builds one; without it only the start's groups are
    built. Needs ``decompose``."""
    from potgame_planner.receding.solver import LocalSolver
    spec = load_scenario(SWARM)
    base = dict(backend="ipopt", fallback_backend="altro", decompose=True,
                human_model="exogenous", certify=False, decompose_primary_max_agents=4)
    counts = {}
    for on in (False, True):
        cfg = PlannerConfig(**base, decompose_build_shapes=on)
        problem = build_problem(spec, cfg)
        for s in (problem.settings, problem.fallback_settings, problem.large_settings):
            s.altro_codegen = "off"
        solver = LocalSolver(problem, cfg)
        c = solver.components
        counts[on] = (c.primary.built, c.fallback.built, c.large.built)
    small = group_shapes(DRONES, RODS, limit=4)
    assert counts[True] == (len(small), len(small), 14 - len(small))   # >4 drones: IPOPT
    assert sum(counts[False]) < 14 and counts[False][1] == 0
    with pytest.raises(PlannerConfigError, match="decompose_build_shapes"):
        PlannerConfig(decompose_build_shapes=True).validate()
