"""The PyBullet physics client: connection, gravity, ground, stepping.

Every PyBullet call in this package passes ``physicsClientId`` explicitly, so
several worlds can coexist in one process (tests do that).
"""

from __future__ import annotations

import pybullet as pb

from .crazyflie import GRAVITY


class PhysicsWorld:
    """A PyBullet world with gravity and a ground plane at ``z = 0``.

    Parameters
    ----------
    physics_dt : float
        Fixed physics step in s.
    gui : bool
        Connect with ``pybullet.GUI`` instead of ``pybullet.DIRECT``.
    solver_iterations : int
        Constraint-solver iterations per step (more = stiffer rod joints).
    gravity : float
        Gravitational acceleration in m/s^2 (along world -z).

    Notes
    -----
    Use as a context manager or call :meth:`close`.
    """

    def __init__(self, physics_dt: float, gui: bool = False, solver_iterations: int = 100,
                 gravity: float = GRAVITY) -> None:
        self.dt = float(physics_dt)
        self.client = pb.connect(pb.GUI if gui else pb.DIRECT)
        if self.client < 0:
            raise RuntimeError("could not connect to PyBullet")
        cid = self.client
        pb.resetSimulation(physicsClientId=cid)
        pb.setGravity(0.0, 0.0, -gravity, physicsClientId=cid)
        pb.setTimeStep(self.dt, physicsClientId=cid)
        pb.setPhysicsEngineParameter(numSolverIterations=int(solver_iterations),
                                     physicsClientId=cid)
        if gui:
            pb.configureDebugVisualizer(pb.COV_ENABLE_GUI, 0, physicsClientId=cid)
        self.ground = self._make_ground()
        self.steps = 0

    def _make_ground(self) -> int:
        cid = self.client
        half = [50.0, 50.0, 0.05]
        col = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=half, physicsClientId=cid)
        vis = pb.createVisualShape(pb.GEOM_BOX, halfExtents=half,
                                   rgbaColor=[0.8, 0.8, 0.8, 1.0], physicsClientId=cid)
        return pb.createMultiBody(baseMass=0.0, baseCollisionShapeIndex=col,
                                  baseVisualShapeIndex=vis, basePosition=[0.0, 0.0, -0.05],
                                  physicsClientId=cid)

    @property
    def time(self) -> float:
        """Sim time in s (steps times the step)."""
        return self.steps * self.dt

    def step(self) -> None:
        """Advance one physics step (external forces are cleared after it)."""
        pb.stepSimulation(physicsClientId=self.client)
        self.steps += 1

    def close(self) -> None:
        """Disconnect from PyBullet (idempotent)."""
        if self.client is not None and self.client >= 0:
            try:
                pb.disconnect(physicsClientId=self.client)
            except pb.error:
                pass
            self.client = None

    def __enter__(self) -> "PhysicsWorld":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
