"""The guardian's decision, without ROS: which drones to hand over, and when."""
from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Dict, List, Optional, Tuple

from potgame_shared import fields as F

ACTIONS = ("hold", "land")
FIRMWARE_CUTOFF_S = 2.0
"""Crazyflie firmware: motors stop 2 s after the last streamed setpoint."""
STALL_PERIODS = 3
"""A check more than this many check periods after the previous one follows a stall
of the guardian itself (:class:`SilenceWatch`)."""
SETTLE_S = 0.1
"""After such a stall, nothing is decided for this long (s): the messages queued
meanwhile arrive first (measured within 5 ms; 0.1 s is two setpoint periods at 20 Hz)."""


class GuardianConfigError(F.FieldError):
    """A guardian parameter is invalid; the message starts with its name."""


@dataclass
class GuardianConfig:
    """Parameters of ``guardian_node`` (the defaults are the one source of truth).

    Attributes
    ----------
    scenario : str
        Scenario YAML naming the drones (empty = the package's default scenario).
    drones : list of str
        Drones to guard; empty = every drone of the scenario.
    command_interface : str
        ``standard`` (this project's simulator) or ``crazyswarm2`` (a
        Crazyswarm2 server: ``crazyflie_interfaces`` setpoint and service types).
    silence_timeout_s : float
        A drone whose setpoint stream has been silent this long (s, wall
        clock) after it started is handed over.  Well below the firmware's
        0.5 s stabilize timeout, above the planner's 0.05 s stream period.
    heartbeat_timeout_s : float
        Every streamed drone is handed over when ``/planner/status`` has been
        silent this long (s) after it was first heard; 0 = do not watch it.
    action : str
        After ``notify_setpoints_stop``: ``hold`` (the high-level commander
        holds position) or ``land``.
    land_duration_s : float
        ``land``: descent time (s).
    land_height_m : float
        ``land``: final height (m above the floor).
    check_rate_hz : float
        How often the guardian checks (Hz).
    """

    scenario: str = field(default="", metadata={"doc": "scenario YAML naming the drones "
                                                        "(empty = the package default)"})
    drones: list = field(default_factory=list, metadata={
        "doc": "drones to guard (empty = every drone of the scenario)"})
    command_interface: str = field(default="standard", metadata={
        "doc": "standard | crazyswarm2 (setpoint and service types)"})
    silence_timeout_s: float = field(default=0.3, metadata={
        "doc": "hand a drone over when its setpoints stop this long (s)"})
    heartbeat_timeout_s: float = field(default=1.0, metadata={
        "doc": "hand every drone over when /planner/status stops this long (s); 0 = off"})
    action: str = field(default="hold", metadata={"doc": "hold | land after "
                                                         "notify_setpoints_stop"})
    land_duration_s: float = field(default=3.0, metadata={"doc": "land: descent time (s)"})
    land_height_m: float = field(default=0.0, metadata={"doc": "land: final height (m)"})
    check_rate_hz: float = field(default=50.0, metadata={"doc": "check rate (Hz)"})

    def validate(self) -> "GuardianConfig":
        """Check every field; raise :class:`GuardianConfigError` naming the bad one."""
        err = GuardianConfigError
        F.text("scenario", self.scenario, error=err)
        if isinstance(self.drones, (str, bytes)) or not isinstance(self.drones, (list, tuple)):
            raise err("drones", f"expected a list of names, got {self.drones!r}")
        for i, name in enumerate(self.drones):
            F.text(f"drones[{i}]", name, nonempty=True, error=err)
        self.drones = list(self.drones)
        F.choice("command_interface", self.command_interface, ("standard", "crazyswarm2"),
                 error=err)
        F.choice("action", self.action, ACTIONS, error=err)
        self.silence_timeout_s = F.number("silence_timeout_s", self.silence_timeout_s,
                                          above=0.0, maximum=0.5, error=err)
        self.heartbeat_timeout_s = F.number("heartbeat_timeout_s", self.heartbeat_timeout_s,
                                            minimum=0.0, maximum=FIRMWARE_CUTOFF_S / 2,
                                            error=err)
        self.land_duration_s = F.number("land_duration_s", self.land_duration_s, above=0.0,
                                        error=err)
        self.land_height_m = F.number("land_height_m", self.land_height_m, minimum=0.0,
                                      error=err)
        self.check_rate_hz = F.number("check_rate_hz", self.check_rate_hz, minimum=10.0,
                                      error=err)
        return self

    @classmethod
    def field_names(cls) -> List[str]:
        return [f.name for f in fields(cls)]


class SilenceWatch:
    """Tracks when each drone's stream and the planner's heartbeat were last heard.

    A drone is *armed* once a setpoint for it has been seen; :meth:`due`
    returns the armed drones that must be handed over now and disarms them,
    so each silence is acted on once.  A new setpoint re-arms the drone (a
    restarted planner takes over again).

    The caller's own stalls: the times given to :meth:`saw_setpoint` are
    when the caller *processed* a message, not when it arrived.  After the
    caller itself stood still, every stream looks silent although setpoints
    are on their way.  Measured in ``guardian_node`` (2-core machine, the
    ROS replay flights): while the simulator's service endpoints matched its
    clients, the executor blocked in DDS's wait for 0.30-0.35 s, and so did
    the delivery of the setpoints that came meanwhile; the first checks
    after it ran before they arrived (one 2.5 ms later still saw a 0.325 s
    silence) and handed a streaming drone over.  So with ``check_period_s``
    a check that comes more than :data:`STALL_PERIODS` periods after the
    previous one starts a settling time of :data:`SETTLE_S` in which
    nothing is decided (the stall is recorded in :attr:`stalls`).  A
    stream that really stopped is handed over at most ``SETTLE_S`` later;
    a caller that is late at every check still decides at every other one.

    Parameters
    ----------
    drones : list of str
    silence_timeout_s, heartbeat_timeout_s : float
        See :class:`GuardianConfig` (``heartbeat_timeout_s = 0``: not watched).
    check_period_s : float, optional
        The period (s) at which :meth:`due` is called; None = every call
        decides (no stall detection).
    """

    def __init__(self, drones, silence_timeout_s: float, heartbeat_timeout_s: float = 0.0,
                 check_period_s: Optional[float] = None):
        self.drones = list(drones)
        self.silence_timeout_s = float(silence_timeout_s)
        self.heartbeat_timeout_s = float(heartbeat_timeout_s)
        self.check_period_s = None if check_period_s is None else float(check_period_s)
        self.last_setpoint: Dict[str, Optional[float]] = {d: None for d in self.drones}
        self.armed: Dict[str, bool] = {d: False for d in self.drones}
        self.last_heartbeat: Optional[float] = None
        self.stalls: List[Tuple[float, float]] = []
        """``(t, gap_s)`` of each stall of the caller: the time of the first check after
        it and the gap before that check (s)."""
        self._heartbeat_acted = False
        self._last_check: Optional[float] = None
        self._settle_until = float("-inf")
        self._skipped_last = False

    def saw_setpoint(self, drone: str, t: float) -> None:
        """A setpoint for ``drone`` was seen at time ``t`` (s)."""
        if drone in self.last_setpoint:
            self.last_setpoint[drone] = t
            self.armed[drone] = True

    def saw_heartbeat(self, t: float) -> None:
        """The planner's status was seen at time ``t`` (s)."""
        self.last_heartbeat = t
        self._heartbeat_acted = False

    def handed_over(self, drone: str) -> None:
        """The planner handed ``drone`` over itself (its status said so): nothing to guard.

        Disarms the drone until its next setpoint, so an intended silence (the
        planner's own hand-over on Ctrl-C or before a landing) is not acted on
        a second time.
        """
        if drone in self.armed:
            self.armed[drone] = False

    def due(self, t: float) -> Dict[str, str]:
        """Drones to hand over at time ``t``, each with the reason; disarms them.

        Empty within :data:`SETTLE_S` after a stall of the caller (recorded
        in :attr:`stalls`; see the class docstring).
        """
        if self._stalled_before(t):
            return {}
        out = {}
        # one hand-over per heartbeat silence, even if setpoints keep re-arming drones
        heart_silent = (self.heartbeat_timeout_s > 0 and self.last_heartbeat is not None
                        and t - self.last_heartbeat > self.heartbeat_timeout_s
                        and not self._heartbeat_acted)
        for d in self.drones:
            if not self.armed[d]:
                continue
            silent = t - self.last_setpoint[d]
            if silent > self.silence_timeout_s:
                out[d] = f"no setpoint for {silent:.3f} s"
            elif heart_silent:
                out[d] = f"no planner heartbeat for {t - self.last_heartbeat:.3f} s"
            if d in out:
                self.armed[d] = False
        if heart_silent:
            self._heartbeat_acted = True
        return out

    def _stalled_before(self, t: float) -> bool:
        """This check lies within :data:`SETTLE_S` after a stall of the caller."""
        gap = None if self._last_check is None else t - self._last_check
        self._last_check = t
        if (self.check_period_s is not None and gap is not None
                and gap > STALL_PERIODS * self.check_period_s and not self._skipped_last):
            self.stalls.append((t, gap))
            self._settle_until = t + SETTLE_S
        self._skipped_last = t < self._settle_until
        return self._skipped_last
