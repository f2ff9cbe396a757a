"""potgame_planner: constrained dynamic potential games for multi-agent planning.

Build a :class:`Game` (agents with dynamics, costs and bounds; shared
constraints), hand it to :class:`PotentialOCP` once, and call ``solve``
as often as needed (the solver is ``SolverSettings.backend``, one of
:mod:`potgame_planner.backends`);
:meth:`potgame_planner.certificate.EquilibriumCertifier.certify` checks the
result is a generalized Nash equilibrium by solving every agent's best
response.  Nothing here imports ROS.
"""
from .constraints import (CylinderClearance, CylinderObstacle, FixedDistance, MaxSpeed,
                          MinDistance, SphereObstacle, pairwise_min_distance)
from .costs import CustomCost, QuadraticCost, StageView
from .dynamics import Dynamics, human, integrator, make_dynamics, unicycle
from .game import Agent, Game
from .ocp import PotentialOCP, TrajectoryOCP
from .potential import NotAPotentialGameError, build_potential, check_potential_structure
from .settings import SolverSettings
from .solution import Solution

__version__ = "0.1.0"

__all__ = [
    "Agent", "Game", "Dynamics", "unicycle", "integrator", "human", "make_dynamics",
    "QuadraticCost", "CustomCost", "StageView",
    "MinDistance", "FixedDistance", "CylinderClearance", "SphereObstacle", "CylinderObstacle",
    "MaxSpeed", "pairwise_min_distance",
    "PotentialOCP", "TrajectoryOCP", "SolverSettings", "Solution",
    "NotAPotentialGameError", "build_potential", "check_potential_structure",
]
