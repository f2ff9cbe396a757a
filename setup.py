"""Packaging for the ament_python package ``potgame``.

Two import packages live under ``src/``: ``potgame_planner`` (the game
library, the ``potgame`` CLI and the planner node) and ``potgame_sim`` (the
PyBullet simulator and its node).  ``colcon build`` installs the console
scripts into ``lib/potgame/`` (see ``setup.cfg``), which is where
``ros2 run potgame <executable>`` looks for them.
"""

import os

from setuptools import find_packages, setup

PACKAGE_NAME = 'potgame'

# Directory of this file, with symlinks resolved: `colcon build
# --symlink-install` runs a symlink to this file from inside build/potgame.
HERE = os.path.dirname(os.path.realpath(__file__))

# Files under config/ that are never installed.
_SKIP_DIRS = {'__pycache__'}
_SKIP_SUFFIXES = ('.pyc', '.pyo', '~', '.swp', '.orig', '.rej')


def config_data_files(top='config'):
    """Map every file under ``config/`` to ``share/potgame/config/...``.

    Globbed each time setup.py runs, so a new scenario, parameter file or
    launch file is installed by the next ``colcon build`` without editing this
    file.  Subfolders are preserved (``config/scenarios/x.yaml`` ->
    ``share/potgame/config/scenarios/x.yaml``).  Paths are relative, as colcon
    requires.

    Returns
    -------
    list of (str, list of str)
        ``(install_dir, [source_file, ...])`` pairs, sorted.
    """
    entries = []
    root = os.path.join(HERE, top)
    for dirpath, dirnames, filenames in os.walk(root):
        dirnames[:] = sorted(
            d for d in dirnames if d not in _SKIP_DIRS and not d.startswith('.'))
        files = sorted(
            os.path.relpath(os.path.join(dirpath, f), HERE)
            for f in filenames
            if not f.startswith('.') and not f.endswith(_SKIP_SUFFIXES)
            and os.path.isfile(os.path.join(dirpath, f)))
        if files:
            rel_dir = os.path.relpath(dirpath, HERE)
            entries.append(
                (os.path.join('share', PACKAGE_NAME, rel_dir), files))
    return entries


setup(
    name=PACKAGE_NAME,
    version='0.1.0',
    description=(
        'Constrained dynamic potential game planner for Crazyflie swarms, '
        'with a PyBullet simulator'),
    license='Apache-2.0',
    maintainer='potgame maintainers',
    maintainer_email='maintainers@users.noreply.potgame.example',
    python_requires='>=3.10',
    package_dir={'': 'src'},
    packages=find_packages('src'),
    # the C recursion compiled into altro's libraries (altro/riccati.py)
    package_data={'potgame_planner.altro': ['riccati.c']},
    data_files=[
        ('share/ament_index/resource_index/packages',
            ['resource/' + PACKAGE_NAME]),
        ('share/' + PACKAGE_NAME, ['package.xml']),
    ] + config_data_files(),
    # ROS packages (rclpy, *_msgs) are not listed: they come from ROS (apt)
    # or from the ros-jazzy-* wheels pinned in requirements.txt.
    install_requires=['casadi', 'numpy', 'pybullet', 'pyyaml', 'matplotlib'],
    # colcon's pytest step is chosen only when 'pytest' is a test dependency
    # in setup.py (tests_require or extras_require['test']); package.xml's
    # test_depend is not consulted for that.
    extras_require={'test': ['pytest']},
    zip_safe=False,
    entry_points={
        'console_scripts': [
            'planner_node = potgame_planner.ros.planner_node:main',
            'sim_node = potgame_sim.ros.sim_node:main',
            'guardian_node = potgame_guardian.ros.guardian_node:main',
            'potgame = potgame_planner.cli:main',
        ],
    },
)
