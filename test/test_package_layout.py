"""Package-level checks: the colcon install and the layer rules of every module.

``ros2 run potgame <exe>`` looks the package up in the ament index of every
prefix on ``AMENT_PREFIX_PATH`` and executes ``<prefix>/lib/potgame/<exe>``;
``ros2 launch`` and the nodes read ``<prefix>/share/potgame/...``.  These tests
check exactly those files in the colcon install.  They run under
``colcon test`` (which puts the install of this package first on
``AMENT_PREFIX_PATH``) and under plain ``pytest`` from the repository root
(which falls back to ``<repo>/install/potgame``).  A missing install is a
failure, never a skip: run ``make build`` (or ``scripts/setup.sh``) first.
"""

import ast
import filecmp
import os
from pathlib import Path
import subprocess
import sys
import textwrap

import pytest

PACKAGE = 'potgame'
REPO = Path(__file__).resolve().parents[1]
EXECUTABLES = {
    # executable name -> module whose main() it runs (setup.py entry points)
    'planner_node': 'potgame_planner.ros.planner_node',
    'sim_node': 'potgame_sim.ros.sim_node',
    'potgame': 'potgame_planner.cli',
}
MARKER = Path('share', 'ament_index', 'resource_index', 'packages', PACKAGE)
# Modules that must not be needed by `import potgame_planner` / `potgame_sim`.
ROS_MODULES = (
    'rclpy', 'rcl_interfaces', 'builtin_interfaces', 'geometry_msgs',
    'nav_msgs', 'std_msgs', 'trajectory_msgs', 'visualization_msgs',
    'rosgraph_msgs', 'ament_index_python', 'launch', 'launch_ros',
)
# Files under config/ that setup.py deliberately does not install.
_SKIP_SUFFIXES = ('.pyc', '.pyo', '~', '.swp', '.orig', '.rej')


def _find_install_prefix():
    """Return the install prefix of ``potgame`` and how it was found."""
    for entry in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep):
        if entry and (Path(entry) / MARKER).is_file():
            return Path(entry), 'AMENT_PREFIX_PATH'
    fallback = REPO / 'install' / PACKAGE
    if (fallback / MARKER).is_file():
        return fallback, 'fallback <repo>/install/potgame'
    pytest.fail(
        f'no colcon install of {PACKAGE!r} found: no entry of '
        f'AMENT_PREFIX_PATH={os.environ.get("AMENT_PREFIX_PATH", "")!r} '
        f'contains {MARKER}, and {fallback / MARKER} does not exist. '
        'Run `make build` (colcon build) first.', pytrace=False)


@pytest.fixture(scope='module')
def prefix():
    return _find_install_prefix()[0]


def _installed_config_files():
    """Source files under config/ that must have an installed twin."""
    files = []
    for path in sorted((REPO / 'config').rglob('*')):
        rel = path.relative_to(REPO)
        if (not path.is_file() or path.name.endswith(_SKIP_SUFFIXES)
                or any(p.startswith('.') or p == '__pycache__'
                       for p in rel.parts)):
            continue
        files.append(rel)
    return files


def test_ament_index_marker(prefix):
    assert (prefix / MARKER).is_file()


@pytest.mark.parametrize('exe', sorted(EXECUTABLES))
def test_executable_installed(prefix, exe):
    path = prefix / 'lib' / PACKAGE / exe
    assert path.is_file(), (
        f'{path} missing: `ros2 run {PACKAGE} {exe}` would fail. '
        'Check setup.cfg ([install] install_scripts=$base/lib/potgame).')
    assert os.access(path, os.X_OK), f'{path} is not executable'
    first_line = path.read_text(encoding='utf-8').splitlines()[0]
    assert first_line.startswith('#!'), f'{path} has no shebang'
    interpreter = first_line[2:].strip().split()[0]
    assert os.access(interpreter, os.X_OK), (
        f'{path}: interpreter {interpreter} does not exist; rebuild')


@pytest.mark.parametrize('exe', sorted(EXECUTABLES))
def test_executable_module_resolves(prefix, exe):
    """The module behind each executable is importable by its interpreter.

    Only located (``importlib.util.find_spec``), not imported, so this needs
    no ROS graph; it runs outside the repository so the source tree is not on
    ``sys.path`` by accident.
    """
    path = prefix / 'lib' / PACKAGE / exe
    if not path.is_file():
        pytest.fail(f'{path} missing', pytrace=False)
    interpreter = path.read_text(
        encoding='utf-8').splitlines()[0][2:].strip().split()[0]
    module = EXECUTABLES[exe]
    code = textwrap.dedent(f"""
        import importlib.util, sys
        spec = importlib.util.find_spec({module!r})
        sys.exit(0 if spec is not None and spec.origin else 3)
    """)
    proc = subprocess.run(
        [interpreter, '-c', code], cwd=prefix, capture_output=True,
        text=True, timeout=120)
    assert proc.returncode == 0, (
        f'{exe}: module {module} not found by {interpreter} '
        f'(rc={proc.returncode}):\n{proc.stdout}{proc.stderr}')


def test_package_xml_installed(prefix):
    from catkin_pkg.package import parse_package

    path = prefix / 'share' / PACKAGE / 'package.xml'
    assert path.is_file(), f'{path} missing'
    # parse_package also validates (e.g. the maintainer e-mail): an invalid
    # manifest makes colcon treat the package as plain Python.
    pkg = parse_package(str(path))
    assert pkg.name == PACKAGE
    assert pkg.package_format == 3
    assert pkg.get_build_type() == 'ament_python'


def test_scenarios_exist_in_source():
    scenarios = sorted((REPO / 'config' / 'scenarios').glob('*.yaml'))
    assert scenarios, f'no scenario files in {REPO / "config" / "scenarios"}'


def test_config_files_installed(prefix):
    """Every file under config/ (YAML, launch files, ...) has a twin in share/."""
    sources = _installed_config_files()
    assert any(s.suffix == '.yaml' for s in sources), 'no YAML under config/'
    missing, stale = [], []
    for rel in sources:
        twin = prefix / 'share' / PACKAGE / rel
        if not twin.is_file():
            missing.append(str(rel))
        elif not filecmp.cmp(REPO / rel, twin, shallow=False):
            stale.append(str(rel))
    assert not missing, (
        f'not installed under {prefix / "share" / PACKAGE}: {missing}; '
        'rebuild (colcon build) - setup.py globs config/ at build time')
    assert not stale, f'installed copies differ from the source: {stale}'


@pytest.mark.parametrize('package', ['potgame_planner', 'potgame_sim'])
def test_import_without_ros(package):
    """``import <package>`` works when no ROS module can be imported."""
    code = textwrap.dedent(f"""
        import sys

        BLOCKED = {ROS_MODULES!r}

        class BlockRos:
            def find_spec(self, name, path=None, target=None):
                if name.split('.')[0] in BLOCKED:
                    raise ImportError(f'{{name}} is blocked by this test')
                return None

        sys.meta_path.insert(0, BlockRos())
        import {package}
        loaded = sorted(m for m in sys.modules if m.split('.')[0] in BLOCKED)
        assert not loaded, loaded
        print({package}.__file__)
    """)
    env = dict(os.environ)
    env['PYTHONPATH'] = os.pathsep.join(
        [str(REPO / 'src')] + [p for p in env.get('PYTHONPATH', '').split(
            os.pathsep) if p])
    proc = subprocess.run(
        [sys.executable, '-c', code], cwd=REPO, env=env, capture_output=True,
        text=True, timeout=300)
    assert proc.returncode == 0, (
        f'import {package} failed with ROS blocked:\n'
        f'{proc.stdout}{proc.stderr}')
    imported_from = Path(proc.stdout.strip().splitlines()[-1]).resolve()
    assert REPO / 'src' in imported_from.parents, imported_from


# ------------------------------------------------------------ layer rules
def _is_ros_module(name):
    """A ROS client library, message/interface package or ROS tool (by top-level name)."""
    root = name.split('.')[0]
    return (root in ROS_MODULES or root.endswith(('_msgs', '_interfaces', '_srvs'))
            or root.startswith(('rcl', 'rosidl', 'rosbag2', 'rmw', 'tf2')))


def _source_modules():
    """Every module of every package under src/: (dotted name, path, is_package)."""
    out = []
    for init in sorted((REPO / 'src').glob('*/__init__.py')):
        pkg_dir = init.parent
        for path in sorted(pkg_dir.rglob('*.py')):
            rel = path.relative_to(REPO / 'src').with_suffix('')
            parts = list(rel.parts)
            if '__pycache__' in parts:
                continue
            is_pkg = parts[-1] == '__init__'
            if is_pkg:
                parts = parts[:-1]
            out.append(('.'.join(parts), path, is_pkg))
    return out


def _imports(module, path, is_pkg):
    """Absolute names of everything ``path`` imports, anywhere in it (lazy imports too)."""
    tree = ast.parse(path.read_text(encoding='utf-8'), str(path))
    package = module.split('.') if is_pkg else module.split('.')[:-1]
    names = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[:len(package) - node.level + 1]
                stem = '.'.join(base + ([node.module] if node.module else []))
            else:
                stem = node.module
            # `from pkg import sub` may import the submodule pkg.sub
            names += [stem] + [f'{stem}.{a.name}' for a in node.names]
    return names


def _in_ros_layer(module):
    return 'ros' in module.split('.')[1:]


MODULES = _source_modules()


def test_every_package_under_src_is_checked():
    packages = {m.split('.')[0] for m, _, _ in MODULES}
    assert {'potgame_planner', 'potgame_sim', 'potgame_shared'} <= packages
    assert len(MODULES) > 40
    # the walk resolves relative imports (what the rules below rely on)
    planner = next(m for m in MODULES if m[0] == 'potgame_planner.receding.planner')
    assert 'potgame_planner.receding.config.PlannerConfig' in _imports(*planner)
    assert 'potgame_planner.scenario' in _imports(*planner)


def test_no_ros_import_outside_a_ros_subpackage():
    """Only modules inside a ``ros/`` subpackage may import rclpy, messages, launch, ..."""
    bad = []
    for module, path, is_pkg in MODULES:
        if _in_ros_layer(module):
            continue
        for name in _imports(module, path, is_pkg):
            if _is_ros_module(name) or _in_ros_layer(name):
                bad.append(f'{module} imports {name}')
    assert not bad, bad


def test_simulator_imports_only_the_scenario_of_the_planner():
    """potgame_sim: nothing of the planner outside ros/; its ros/ only the scenario."""
    bad = []
    for module, path, is_pkg in MODULES:
        if module.split('.')[0] != 'potgame_sim':
            continue
        for name in _imports(module, path, is_pkg):
            if name.split('.')[0] != 'potgame_planner':
                continue
            allowed = _in_ros_layer(module) and (
                name == 'potgame_planner.scenario'
                or name.startswith('potgame_planner.scenario.'))
            if not allowed:
                bad.append(f'{module} imports {name}')
    assert not bad, bad


def test_every_module_outside_ros_imports_with_ros_blocked():
    """Import each non-``ros`` module (one process, ROS blocked): none needs ROS at import."""
    modules = [m for m, _, _ in MODULES if not _in_ros_layer(m)]
    code = textwrap.dedent(f"""
        import importlib, sys

        BLOCKED = {ROS_MODULES!r}

        class BlockRos:
            def find_spec(self, name, path=None, target=None):
                root = name.split('.')[0]
                if (root in BLOCKED or root.endswith(('_msgs', '_interfaces', '_srvs'))
                        or root.startswith(('rcl', 'rosidl', 'rosbag2', 'rmw', 'tf2'))):
                    raise ImportError(f'{{name}} is blocked by this test')
                return None

        sys.meta_path.insert(0, BlockRos())
        for m in {modules!r}:
            importlib.import_module(m)
        loaded = sorted(m for m in sys.modules if m.split('.')[0] in BLOCKED
                        or '.ros.' in m + '.' and m.split('.')[0].startswith('potgame'))
        assert not loaded, loaded
        print(len({modules!r}))
    """)
    env = dict(os.environ)
    env['PYTHONPATH'] = os.pathsep.join(
        [str(REPO / 'src')] + [p for p in env.get('PYTHONPATH', '').split(
            os.pathsep) if p])
    env.setdefault('MPLBACKEND', 'Agg')
    proc = subprocess.run(
        [sys.executable, '-c', code], cwd=REPO, env=env, capture_output=True,
        text=True, timeout=300)
    assert proc.returncode == 0, (
        f'a module outside ros/ failed to import with ROS blocked:\n'
        f'{proc.stdout}{proc.stderr}')
    assert int(proc.stdout.strip().splitlines()[-1]) == len(modules)
