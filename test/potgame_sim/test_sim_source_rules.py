"""Source-level rules of potgame_sim: explicit PyBullet clients, no ROS outside ros/,
nothing of the planner but its scenario definitions (``potgame_planner.scenario``)."""

import ast
from pathlib import Path
import subprocess
import sys

PKG = Path(__file__).resolve().parents[2] / "src" / "potgame_sim"
ROS_ROOTS = {"rclpy", "rcl_interfaces", "builtin_interfaces", "geometry_msgs", "std_msgs",
             "trajectory_msgs", "rosgraph_msgs", "ament_index_python", "potgame_planner",
             "nav_msgs", "visualization_msgs", "launch", "launch_ros"}
PLANNER_ALLOWED_IN_ROS = {"potgame_planner.scenario"}


def _core_files():
    return [p for p in PKG.rglob("*.py") if "ros" not in p.relative_to(PKG).parts]


def _ros_files():
    return [p for p in PKG.rglob("*.py") if "ros" in p.relative_to(PKG).parts]


def _imports(path):
    """Absolute module names imported by ``path`` (``from x import y`` -> ``x`` and ``x.y``)."""
    names = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0:
            names += [node.module] + [f"{node.module}.{a.name}" for a in node.names]
    return names


def test_every_pybullet_call_names_its_client():
    missing = []
    for path in PKG.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
                    and isinstance(node.func.value, ast.Name) and node.func.value.id == "pb"
                    and node.func.attr != "connect"
                    and not any(k.arg == "physicsClientId" for k in node.keywords)):
                missing.append(f"{path.name}:{node.lineno} pb.{node.func.attr}")
    assert not missing, missing


def test_no_ros_or_planner_imports_in_the_core():
    offenders = [f"{path.name}: {n}" for path in _core_files() for n in _imports(path)
                 if n.split(".")[0] in ROS_ROOTS or n.startswith("potgame_shared.ros")]
    assert not offenders, offenders


def test_the_ros_layer_imports_only_the_scenario_of_the_planner():
    assert _ros_files(), PKG
    offenders = []
    for path in _ros_files():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                mods = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                mods = [node.module]
            else:
                continue
            offenders += [f"{path.name}: {m}" for m in mods if m.split(".")[0] == "potgame_planner"
                          and m not in PLANNER_ALLOWED_IN_ROS]
    assert not offenders, offenders


def test_the_simulator_loads_without_the_planners_ros_layer():
    # importing the sim node must not pull in potgame_planner.ros (nor anything else of the
    # planner but the scenario definitions and what they need)
    code = ("import sys; import potgame_sim.ros.sim_node; "
            "bad = sorted(m for m in sys.modules if m.startswith('potgame_planner.ros')); "
            "assert not bad, bad")
    subprocess.run([sys.executable, "-c", code], check=True, cwd=PKG.parent)


def test_import_works_without_rclpy():
    code = ("import sys; sys.modules['rclpy'] = None; import potgame_sim, potgame_sim.pacing; "
            "assert not any(m.split('.')[0] in {'rclpy', 'geometry_msgs'} for m in sys.modules "
            "if sys.modules[m] is not None)")
    subprocess.run([sys.executable, "-c", code], check=True, cwd=PKG.parent,
                   env={"PYTHONPATH": str(PKG.parent), "PATH": "/usr/bin:/bin"})
