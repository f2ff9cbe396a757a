"""One simulated world: drones, rod, humans, controllers and the monitor.

:class:`Simulation` wires the parts together and advances them on the
control clock: each :meth:`Simulation.step` runs the controllers once (on the
state at the start of the period), then ``substeps`` physics steps with the
rotor forces held, then moves the humans and updates the monitor.

Disturbances (:mod:`potgame_sim.disturbances`, off by default): before every
physics step the wind/gust force is applied at each drone's centre of mass,
next to the rotor forces; after every control step one noisy pose
measurement per drone is drawn (:meth:`Simulation.measured_pose`, what the
node publishes). The controllers always use the true state.

Start condition: the drones are spawned at their start poses already
hovering (zero velocity, controllers holding the start position, mode
``HOLD_START``) -- there is no take-off phase. The rod drones' thrust
feed-forward includes half the rod's weight each.
"""

from __future__ import annotations

import numpy as np

from .config import WorldConfig
from .controller import CascadedController, ControllerGains
from .crazyflie import CrazyflieParams
from .disturbances import Disturbances
from .drone_body import DroneBody, DroneState
from .humans import HumanBody, WalkPath
from .monitor import SafetyMonitor
from .rod import Rod
from .rotations import matrix_to_yaw
from .setpoint import WATCHDOG_TIMEOUT_S, ControlMode, Setpoint, SetpointWatchdog
from .world import PhysicsWorld

_COLORS = [(0.1, 0.3, 0.9, 1.0), (0.1, 0.7, 0.3, 1.0), (0.6, 0.1, 0.8, 1.0),
           (0.9, 0.7, 0.1, 1.0)]


class Simulation:
    """A running world built from a validated :class:`WorldConfig`.

    Parameters
    ----------
    config : WorldConfig
        The world; validated here.
    params : CrazyflieParams, optional
        Vehicle parameters (all drones alike).
    gains : ControllerGains, optional
        Controller gains (all drones alike).
    watchdog_timeout_s : float
        Setpoint watchdog timeout in s of sim time.

    Attributes
    ----------
    drone_names, human_names : list of str
        In configuration order.
    monitor : SafetyMonitor
        Updated every control step.
    disturbances : Disturbances
        The seeded wind/gust and pose-noise models.
    """

    def __init__(self, config: WorldConfig, params: CrazyflieParams | None = None,
                 gains: ControllerGains | None = None,
                 watchdog_timeout_s: float = WATCHDOG_TIMEOUT_S) -> None:
        self.config = config.validate()
        self.params = params or CrazyflieParams()
        rates = config.rates
        self.substeps = rates.substeps
        self.control_dt = rates.control_dt
        self.world = PhysicsWorld(rates.physics_dt, gui=config.gui,
                                  gravity=self.params.gravity)
        cid = self.world.client
        self.drone_names = [d.name for d in config.drones]
        payload = {n: 0.0 for n in self.drone_names}
        if config.rod is not None:
            for n in config.rod.drones:
                payload[n] = 0.5 * config.rod.mass
        self.drones: dict[str, DroneBody] = {}
        for k, d in enumerate(config.drones):
            hover = (self.params.mass + payload[d.name]) * self.params.gravity / 4.0
            self.drones[d.name] = DroneBody(cid, d.start, d.yaw, self.params, rates.physics_dt,
                                            initial_thrust=hover,
                                            color=_COLORS[k % len(_COLORS)])
        self.rod: Rod | None = None
        if config.rod is not None:
            r = config.rod
            a, b = (self.drones[n].body for n in r.drones)
            self.rod = Rod(cid, a, b, length=r.length, mass=r.mass, radius=r.radius,
                           attach_offset_z=r.attach_offset_z, max_force=r.max_force)
        self.controllers = {
            n: CascadedController(self.control_dt, self.params, gains, payload_mass=payload[n])
            for n in self.drone_names}
        self.watchdogs = {
            d.name: SetpointWatchdog(Setpoint.position_only(d.start, d.yaw),
                                     timeout_s=watchdog_timeout_s)
            for d in config.drones}
        self.human_names = [h.name for h in config.humans]
        self.humans: dict[str, HumanBody] = {}
        for h in config.humans:
            path = WalkPath(h.start, h.goal, h.waypoints, h.speed_mps, h.start_delay_s)
            self.humans[h.name] = HumanBody(cid, path, h.radius, h.height)
        self.monitor = SafetyMonitor(
            config.monitor, self.drone_names, {d.name: d.goal for d in config.drones},
            self.human_names, [h.radius for h in config.humans],
            [h.height for h in config.humans],
            rod_length=None if config.rod is None else config.rod.length)
        self.disturbances = Disturbances(config.disturbance, len(self.drone_names),
                                         rates.physics_dt)
        self.control_steps = 0
        self._states = {n: b.state() for n, b in self.drones.items()}
        self._measured = self._measure()
        self._update_monitor()

    # --- time -----------------------------------------------------------
    @property
    def time(self) -> float:
        """Sim time in s."""
        return self.control_steps * self.control_dt

    # --- commands -------------------------------------------------------
    def set_setpoint(self, name: str, setpoint: Setpoint) -> bool:
        """Give drone ``name`` a new setpoint, received now (sim time).

        Returns
        -------
        bool
            False if the setpoint was rejected (non-finite); the previous one
            is kept.
        """
        return self.watchdogs[name].feed(setpoint, self.time)

    def mode(self, name: str) -> ControlMode:
        """Controller mode of drone ``name`` (tracking, start hold, watchdog hold)."""
        return self.watchdogs[name].mode

    # --- stepping -------------------------------------------------------
    def step(self, n: int = 1) -> None:
        """Advance ``n`` control periods (each ``substeps`` physics steps)."""
        for _ in range(n):
            now = self.time
            for name, body in self.drones.items():
                st = self._states[name]
                sp = self.watchdogs[name].current(now, st.position, matrix_to_yaw(st.rotation))
                out = self.controllers[name].update(sp, st.position, st.velocity,
                                                    st.rotation, st.omega_body)
                body.set_thrusts(out.thrusts)
            for _ in range(self.substeps):
                for body in self.drones.values():
                    body.apply_forces()
                if self.disturbances.forces_enabled:
                    forces = self.disturbances.step()
                    for body, force in zip(self.drones.values(), forces):
                        body.apply_world_force(force)
                self.world.step()
            self.control_steps += 1
            t = self.time
            for h in self.humans.values():
                h.update(t)
            self._states = {n: b.state() for n, b in self.drones.items()}
            self._measured = self._measure()
            self._update_monitor()

    def _measure(self) -> dict | None:
        """One noisy pose sample per drone, or ``None`` when the noise is off."""
        if not self.disturbances.noise_enabled:
            return None
        pos, quat = self.disturbances.measure(
            np.array([self._states[n].position for n in self.drone_names]),
            np.array([self._states[n].quaternion for n in self.drone_names]))
        return {n: (pos[k], quat[k]) for k, n in enumerate(self.drone_names)}

    def _update_monitor(self) -> None:
        pos = np.array([self._states[n].position for n in self.drone_names])
        rot = np.array([self._states[n].rotation for n in self.drone_names])
        hum = (np.array([self.humans[n].position for n in self.human_names])
               if self.humans else None)
        piv = self.rod.pivots() if self.rod is not None else None
        forces = self.rod.constraint_forces() if self.rod is not None else None
        self.monitor.update(self.time, pos, rot, hum, piv, forces)

    # --- state ----------------------------------------------------------
    def drone_state(self, name: str) -> DroneState:
        """State of drone ``name`` at the end of the last step."""
        return self._states[name]

    def measured_pose(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """Measured (noisy) pose of drone ``name`` at the end of the last step.

        The true pose plus the configured position and yaw noise (see
        :mod:`potgame_sim.disturbances`); one sample per control step, so
        repeated calls within a step return the same values. Without pose
        noise it equals :meth:`drone_state`'s pose.

        Returns
        -------
        position : ndarray, shape (3,)
            Centre of mass in m, world frame.
        quaternion : ndarray, shape (4,)
            Orientation ``(x, y, z, w)``, body to world.
        """
        if self._measured is None:
            st = self._states[name]
            return st.position.copy(), st.quaternion.copy()
        pos, quat = self._measured[name]
        return pos.copy(), quat.copy()

    def human_pose(self, name: str) -> tuple[np.ndarray, tuple]:
        """Position (m, shape (3,), body centre) and quaternion of a human."""
        h = self.humans[name]
        return h.position.copy(), h.quaternion

    def close(self) -> None:
        """Disconnect PyBullet."""
        self.world.close()

    def __enter__(self) -> "Simulation":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
