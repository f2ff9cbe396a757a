"""Source-level rules of potgame_sim: explicit PyBullet clients, no ROS outside ros/."""

import ast
from pathlib import Path
import subprocess
import sys

PKG = Path(__file__).resolve().parents[2] / "src" / "potgame_sim"
ROS_ROOTS = {"rclpy", "rcl_interfaces", "builtin_interfaces", "geometry_msgs", "std_msgs",
             "trajectory_msgs", "rosgraph_msgs", "ament_index_python", "potgame_planner"}


def _core_files():
    return [p for p in PKG.rglob("*.py") if "ros" not in p.relative_to(PKG).parts]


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
    offenders = []
    for path in _core_files():
        for node in ast.walk(ast.parse(path.read_text())):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                names = [node.module]
            offenders += [f"{path.name}: {n}" for n in names if n.split(".")[0] in ROS_ROOTS]
    assert not offenders, offenders


def test_import_works_without_rclpy():
    code = ("import sys; sys.modules['rclpy'] = None; import potgame_sim, potgame_sim.pacing; "
            "assert not any(m.split('.')[0] in {'rclpy', 'geometry_msgs'} for m in sys.modules "
            "if sys.modules[m] is not None)")
    subprocess.run([sys.executable, "-c", code], check=True, cwd=PKG.parent,
                   env={"PYTHONPATH": str(PKG.parent), "PATH": "/usr/bin:/bin"})
