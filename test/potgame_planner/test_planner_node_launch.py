"""config/demo.launch.py, executed with recording stubs: its logic (and that it is valid Python).

What it must build: the planner and the guardian at once, the simulator
after a delay once the planner has started, and a shutdown when the
simulator exits.

ROS ``launch``/``launch_ros`` are not part of the pip environment the tests run
in, so the file is executed against small stand-ins that record what it builds
(which node starts when, with which parameter files, what ends the launch).
"""
import importlib.util
import sys
import types
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
LAUNCH = REPO / "config" / "demo.launch.py"


class _Rec:
    """Records its constructor arguments."""

    def __init__(self, *args, **kwargs):
        self.args, self.kwargs = args, kwargs


def _stub_modules(share: Path):
    names = {
        "launch": ["LaunchDescription"],
        "launch.actions": ["DeclareLaunchArgument", "EmitEvent", "LogInfo",
                           "RegisterEventHandler", "TimerAction"],
        "launch.event_handlers": ["OnProcessExit", "OnProcessStart"],
        "launch.events": ["Shutdown"],
        "launch.substitutions": ["LaunchConfiguration"],
        "launch_ros": [],
        "launch_ros.actions": ["Node"],
        "launch_ros.parameter_descriptions": ["ParameterValue"],
    }
    mods = {}
    for mod, classes in names.items():
        m = types.ModuleType(mod)
        for c in classes:
            setattr(m, c, type(c, (_Rec,), {}))
        mods[mod] = m
    ament = types.ModuleType("ament_index_python.packages")
    ament.get_package_share_directory = lambda pkg: str(share) if pkg == "potgame" else None
    mods["ament_index_python"] = types.ModuleType("ament_index_python")
    mods["ament_index_python.packages"] = ament
    return mods


def test_launch_logic_with_recording_stubs(monkeypatch):
    share = REPO          # config/ lives at <share>/config in an install, <repo>/config here
    for name, mod in _stub_modules(share).items():
        monkeypatch.setitem(sys.modules, name, mod)
    spec = importlib.util.spec_from_file_location("potgame_demo_launch_stubbed", LAUNCH)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    ld = module.generate_launch_description()
    actions = ld.args[0]
    kinds = [type(a).__name__ for a in actions]
    assert kinds.count("DeclareLaunchArgument") == 5
    nodes = [a for a in actions if type(a).__name__ == "Node"]
    assert len(nodes) == 2                    # planner and guardian; the sim starts later
    planner = nodes[0].kwargs
    assert (planner["package"], planner["executable"]) == ("potgame", "planner_node")
    # the guardian from the start (it must see the first setpoints), on the same scenario
    guardian = nodes[1].kwargs
    assert (guardian["package"], guardian["executable"]) == ("potgame", "guardian_node")
    guardian_file, guardian_overrides = guardian["parameters"]
    assert Path(guardian_file) == REPO / "config" / "guardian.yaml"
    assert Path(guardian_file).is_file()
    assert guardian_overrides["scenario"] is planner["parameters"][1]["scenario"]
    assert "use_sim_time" not in guardian_overrides      # steady wall clock
    params_file, overrides = planner["parameters"]
    assert Path(params_file) == REPO / "config" / "planner.yaml" and Path(params_file).is_file()
    assert overrides["use_sim_time"] is True
    handlers = [a.args[0] for a in actions if type(a).__name__ == "RegisterEventHandler"]
    on_start = next(h for h in handlers if type(h).__name__ == "OnProcessStart")
    assert on_start.kwargs["target_action"] is nodes[0]
    timer = on_start.kwargs["on_start"][0]
    sim = timer.kwargs["actions"][0]
    assert type(timer).__name__ == "TimerAction" and type(sim).__name__ == "Node"
    assert sim.kwargs["executable"] == "sim_node"
    sim_file, sim_overrides = sim.kwargs["parameters"]
    assert Path(sim_file) == REPO / "config" / "sim.yaml" and Path(sim_file).is_file()
    assert {"scenario", "gui", "real_time_factor", "human_start_delay_s"} <= set(sim_overrides)
    # the clock waits for the high-level clients of both nodes launched before it
    assert sim_overrides["start_service_clients"] == len(nodes) == 2
    on_exit = next(h for h in handlers if type(h).__name__ == "OnProcessExit")
    assert on_exit.kwargs["target_action"] is sim
    assert any(type(a).__name__ == "EmitEvent" and type(a.kwargs["event"]).__name__ ==
               "Shutdown" for a in on_exit.kwargs["on_exit"])
    default_scenario = next(a for a in actions if type(a).__name__ == "DeclareLaunchArgument"
                            and a.args[0] == "scenario").kwargs["default_value"]
    assert Path(default_scenario).is_file()
