"""One simulated world: drones, rods, humans, controllers and the monitor.

:class:`Simulation` wires the parts together and advances them on the
control clock: each :meth:`Simulation.step` runs the controllers once (on the
state at the start of the period), then ``substeps`` physics steps with the
rotor forces held, then moves the humans and updates the monitor.

Disturbances (:mod:`potgame_sim.disturbances`, off by default): before every
physics step the wind/gust force is applied at each drone's centre of mass,
next to the rotor forces; after every control step one noisy pose
measurement per drone is drawn (:meth:`Simulation.measured_pose`, what the
node publishes). The controllers always use the true state.

What each drone's controller tracks is decided by its firmware commander
(:class:`potgame_sim.commander.Commander`): the newest streamed setpoint
(:meth:`Simulation.set_setpoint`) has priority; 0.5 s after the last one the
watchdog levels the attitude and keeps only the altitude (x/y control off,
the controller's ``level`` mode: the drone drifts), 2 s after it the motors
stop (zero rotor thrust: the drone falls, and the monitor's crash reason
says the watchdog cut the motors).  The high-level commands
(:meth:`takeoff`, :meth:`land`, :meth:`go_to`,
:meth:`notify_setpoints_stop`: after it the high-level commander holds the
position) are recorded in :attr:`Simulation.commands`, with the drone's mode
and stream silence at the call, so a test can tell a hand-over from a
watchdog stage.

Start condition: by default the drones are spawned at their start poses
already hovering (zero velocity, holding the start position, mode
``HOLD_START``).  With ``WorldConfig.start_on_ground`` they rest on the
floor below it, motors off (``ON_GROUND``), until a ``takeoff`` or a
streamed setpoint.  Any number of drones, rods (one per carrying pair) and
people; each rod drone's thrust feed-forward includes half its rod's weight.

Contacts: after every physics step the PyBullet contact points at distance
<= 0 between named bodies (drones, rods ``rod:<a>-<b>``, people; not the
ground) are collected; :meth:`Simulation.contacts` returns those of the last
physics step, and the monitor records each pair's first time.  Two people
never touch in PyBullet (both are static bodies); the monitor's
``min_human_distance_m`` measures them.
"""

from __future__ import annotations

import numpy as np
import pybullet as pb

from .config import WorldConfig
from .commander import SHUTDOWN_TIMEOUT_S, STABILIZE_TIMEOUT_S, Commander, CommanderMode
from .controller import CascadedController, ControllerGains
from .crazyflie import CrazyflieParams
from .disturbances import Disturbances
from .drone_body import DroneBody, DroneState
from .humans import HumanBody, path_for
from .monitor import SafetyMonitor
from .rod import Rod
from .rotations import matrix_to_yaw
from .setpoint import Setpoint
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
    stabilize_timeout_s, shutdown_timeout_s : float
        The firmware watchdog's stages, s of sim time after the last
        streamed setpoint (level attitude; motors off).

    Attributes
    ----------
    drone_names, human_names : list of str
        In configuration order.
    rods : dict of (str, str) to Rod
        Each rod by its drone pair (as in ``WorldConfig.rods``, in its order).
    monitor : SafetyMonitor
        Updated every control step.
    disturbances : Disturbances
        The seeded wind/gust and pose-noise models.
    commanders : dict of str to Commander
        Each drone's firmware commander.
    commands : list of dict
        Every high-level command received, in order: ``t`` (sim s),
        ``drone``, ``command``, ``ok``, ``reason``, ``mode`` (before the
        call) and ``stream_silence_s`` (sim s since the drone's last streamed
        setpoint, ``None`` if it never streamed).
    """

    def __init__(self, config: WorldConfig, params: CrazyflieParams | None = None,
                 gains: ControllerGains | None = None,
                 stabilize_timeout_s: float = STABILIZE_TIMEOUT_S,
                 shutdown_timeout_s: float = SHUTDOWN_TIMEOUT_S) -> None:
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
        for r in config.rods:
            for n in r.drones:
                payload[n] = 0.5 * r.mass
        ground = config.start_on_ground
        # resting on the floor: the collision cylinder's bottom just above z = 0
        rest_z = 0.5 * self.params.collision_height + 1e-3
        self.drones: dict[str, DroneBody] = {}
        for k, d in enumerate(config.drones):
            hover = (self.params.mass + payload[d.name]) * self.params.gravity / 4.0
            spawn = (d.start[0], d.start[1], rest_z) if ground else d.start
            self.drones[d.name] = DroneBody(cid, spawn, d.yaw, self.params, rates.physics_dt,
                                            initial_thrust=0.0 if ground else hover,
                                            color=_COLORS[k % len(_COLORS)])
        self.rods: dict[tuple, Rod] = {}
        for r in config.rods:
            a, b = (self.drones[n].body for n in r.drones)
            self.rods[tuple(r.drones)] = Rod(
                cid, a, b, length=r.length, mass=r.mass, radius=r.radius,
                attach_offset_z=r.attach_offset_z, max_force=r.max_force, name=r.name)
        self.controllers = {
            n: CascadedController(self.control_dt, self.params, gains, payload_mass=payload[n])
            for n in self.drone_names}
        self.commanders = {
            d.name: Commander(Setpoint.position_only(d.start, d.yaw), on_ground=ground,
                              stabilize_timeout_s=stabilize_timeout_s,
                              shutdown_timeout_s=shutdown_timeout_s)
            for d in config.drones}
        self.commands: list[dict] = []
        self.human_names = [h.name for h in config.humans]
        self.humans: dict[str, HumanBody] = {}
        for h in config.humans:
            self.humans[h.name] = HumanBody(cid, path_for(h), h.radius, h.height)
        # named bodies for contacts, in a fixed order (drones, rods, people)
        named = ([(n, b.body) for n, b in self.drones.items()]
                 + [(r.name, r.body) for r in self.rods.values()]
                 + [(n, h.body) for n, h in self.humans.items()])
        self._body_names = {body: name for name, body in named}
        self._body_order = {name: k for k, (name, _) in enumerate(named)}
        self._touching: list = []
        self.monitor = SafetyMonitor(
            config.monitor, self.drone_names, {d.name: d.goal for d in config.drones},
            self.human_names, [h.radius for h in config.humans],
            [h.height for h in config.humans], rods=config.rods, arenas=config.arenas,
            drone_half_extents=(self.params.collision_radius,
                                0.5 * self.params.collision_height))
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
        return self.commanders[name].feed_stream(setpoint, self.time)

    def mode(self, name: str) -> CommanderMode:
        """Commander mode of drone ``name`` (streaming, watchdog stages, high level, ...)."""
        return self.commanders[name].mode

    def phase(self, name: str) -> str:
        """Flight phase of drone ``name`` (:meth:`potgame_sim.commander.Commander.phase`)."""
        return self.commanders[name].phase(self.time)

    def takeoff(self, name: str, height: float, duration_s: float) -> tuple[bool, str]:
        """High-level take-off of ``name`` to ``height`` (m) in ``duration_s`` (s)."""
        return self._command(name, "takeoff", lambda c, now, p, yaw: c.takeoff(
            now, p, yaw, height, duration_s))

    def land(self, name: str, height: float, duration_s: float) -> tuple[bool, str]:
        """High-level landing of ``name`` to ``height`` (m) in ``duration_s``, then motors off."""
        return self._command(name, "land", lambda c, now, p, yaw: c.land(
            now, p, yaw, height, duration_s))

    def go_to(self, name: str, goal, yaw: float, duration_s: float,
              relative: bool = False) -> tuple[bool, str]:
        """High-level move of ``name`` to ``goal`` (m, shape (3,)) and ``yaw`` (rad)."""
        return self._command(name, "go_to", lambda c, now, p, y: c.go_to(
            now, p, y, goal, yaw, duration_s, relative))

    def notify_setpoints_stop(self, name: str, remain_valid_ms: int = 0) -> tuple[bool, str]:
        """Streaming to ``name`` ends: after ``remain_valid_ms`` the high level holds."""
        def stop(c, now, p, yaw):
            if c.notify_setpoints_stop(now, remain_valid_ms):
                return True, f"holding after {int(remain_valid_ms)} ms"
            return False, f"nothing to hand over: {c.mode.value}"
        return self._command(name, "notify_setpoints_stop", stop)

    def _command(self, name: str, kind: str, call) -> tuple[bool, str]:
        """Apply one high-level command at the current sim time and record it."""
        c = self.commanders[name]
        st = self._states[name]
        now = self.time
        last = c.streaming_since
        record = {"t": round(now, 4), "drone": name, "command": kind, "mode": c.mode.value,
                  "stream_silence_s": None if last is None else round(now - last, 4)}
        ok, reason = call(c, now, st.position, matrix_to_yaw(st.rotation))
        record.update(ok=bool(ok), reason=reason)
        self.commands.append(record)
        return ok, reason

    # --- stepping -------------------------------------------------------
    def step(self, n: int = 1) -> None:
        """Advance ``n`` control periods (each ``substeps`` physics steps)."""
        for _ in range(n):
            touched: set = set()
            now = self.time
            for name, body in self.drones.items():
                st = self._states[name]
                task = self.commanders[name].output(now, st.position,
                                                    matrix_to_yaw(st.rotation))
                ctrl = self.controllers[name]
                if task.motors_off:
                    ctrl.reset()            # a later take-off starts without old integral
                    body.set_thrusts(np.zeros(4))
                    continue
                out = ctrl.update(task.setpoint, st.position, st.velocity, st.rotation,
                                  st.omega_body, level=task.level)
                body.set_thrusts(out.thrusts)
            for _ in range(self.substeps):
                for body in self.drones.values():
                    body.apply_forces()
                if self.disturbances.forces_enabled:
                    forces = self.disturbances.step()
                    for body, force in zip(self.drones.values(), forces):
                        body.apply_world_force(force)
                self.world.step()
                self._touching = self._contact_pairs()
                touched.update(self._touching)
            self.control_steps += 1
            t = self.time
            for h in self.humans.values():
                h.update(t)
            self._states = {n: b.state() for n, b in self.drones.items()}
            self._measured = self._measure()
            self._update_monitor(touched)

    def _contact_pairs(self) -> list:
        """Named body pairs touching (contact distance <= 0) after the last physics step."""
        points = pb.getContactPoints(physicsClientId=self.world.client)
        if not points:
            return []
        names, order = self._body_names, self._body_order
        pairs = set()
        for pt in points:
            # PyBullet also lists points up to its contact threshold apart: touching
            # means a contact distance (index 8) of zero or less
            a, b = names.get(pt[1]), names.get(pt[2])
            if a is None or b is None or pt[8] > 0.0:
                continue                # the ground, or not touching
            pairs.add((a, b) if order[a] < order[b] else (b, a))
        return sorted(pairs, key=lambda p: (order[p[0]], order[p[1]]))

    def contacts(self) -> list[tuple[str, str]]:
        """Pairs of bodies in physical contact after the last physics step.

        Returns
        -------
        list of (str, str)
            ``(name_a, name_b)``: drone names, rod names (``rod:<a>-<b>``)
            and person names, each pair once, ``name_a`` first in the order
            drones, rods, people (configuration order within each); contacts
            with the ground are not listed.
        """
        return list(self._touching)

    def _measure(self) -> dict | None:
        """One noisy pose sample per drone, or ``None`` when the noise is off."""
        if not self.disturbances.noise_enabled:
            return None
        pos, quat = self.disturbances.measure(
            np.array([self._states[n].position for n in self.drone_names]),
            np.array([self._states[n].quaternion for n in self.drone_names]))
        return {n: (pos[k], quat[k]) for k, n in enumerate(self.drone_names)}

    def _update_monitor(self, touched=()) -> None:
        pos = np.array([self._states[n].position for n in self.drone_names])
        rot = np.array([self._states[n].rotation for n in self.drone_names])
        hum = (np.array([self.humans[n].position for n in self.human_names])
               if self.humans else None)
        piv = [rod.pivots() for rod in self.rods.values()]
        forces = [rod.constraint_forces() for rod in self.rods.values()]
        phases = {n: self.commanders[n].phase(self.time) for n in self.drone_names}
        self.monitor.update(self.time, pos, rot, hum, piv, forces, phases=phases,
                            contacts=touched)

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
