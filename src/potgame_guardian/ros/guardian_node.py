"""``guardian_node``: never let a drone fall because the planner died.

Parameters: one per field of :class:`potgame_guardian.GuardianConfig`
(``config/guardian.yaml`` lists them with their defaults).

Subscribes, per guarded drone, its setpoint topics ``/<cf>/cmd_full_state``
and ``/<cf>/cmd_position`` (the types of ``command_interface``; reliable,
depth 1) and the planner's heartbeat ``/planner/status``; a drone the status
reports handed over by the planner itself (``lifecycle`` stopping / landing /
landed with an accepted ``notify_setpoints_stop`` or ``land`` in
``lifecycle_calls``) is left alone until it streams again.  On the steady
wall clock (a dead simulator clock must not stop it), ``check_rate_hz``
times a second, it asks :class:`~potgame_guardian.SilenceWatch` which drones
went silent; for each it calls ``/<cf>/notify_setpoints_stop``
(``remain_valid_millisecs = 0``: the high-level commander takes over at once
and holds position) and, with ``action: land``, ``/<cf>/land``.  Each
hand-over is logged with the silence that caused it and published on
``/guardian/status`` (``std_msgs/String`` JSON: ``handovers`` list with
drone, reason, wall time ``t``, ``silence_s``, service outcomes;
``stall_count``, ``longest_stall_s`` and ``recent_stalls`` (the last ten,
each with ``t`` and ``gap_s``): the times this node itself stood still, after
which it settles before it judges a silence
(:class:`~potgame_guardian.SilenceWatch`); and
``services_ready``, per drone, whether the services its hand-over needs
answer -- logged once when they do).  It is published whenever one of them
changes.

Transport: like ``planner_node``, the guardian uses Fast DDS's UDPv4 transport
only (``FASTDDS_BUILTIN_TRANSPORTS=UDPv4`` unless set): a participant killed
with ``kill -9`` leaves shared-memory ports behind that stall everyone who
sends to them by shared memory (~1 s per send, measured), and the guardian
must not freeze exactly when the planner died.

Exit codes: 0 after Ctrl-C/shutdown, 2 on a bad parameter or scenario.
"""
from __future__ import annotations

import json
import os
import sys
from dataclasses import MISSING, fields

import rclpy
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String

from potgame_planner.scenario import ScenarioError, load_scenario
from potgame_shared.ros import highlevel as hl

from ..watch import SETTLE_S, GuardianConfig, GuardianConfigError, SilenceWatch

EXIT_OK, EXIT_CONFIG = 0, 2
_RECENT_STALLS = 10
_OWN_HANDOVER = ("stopping", "landing", "landed")
"""planner_node lifecycle phases in which it hands the drones over itself."""
_RELIABLE_1 = QoSProfile(reliability=ReliabilityPolicy.RELIABLE,
                         history=HistoryPolicy.KEEP_LAST, depth=1)


def _setpoint_types(interface: str):
    """``{topic suffix: message class}`` of the setpoint streams for ``interface``."""
    if interface == "crazyswarm2":
        from crazyflie_interfaces.msg import FullState, Position
        return {"cmd_full_state": FullState, "cmd_position": Position}
    from geometry_msgs.msg import PoseStamped
    from trajectory_msgs.msg import MultiDOFJointTrajectory
    return {"cmd_full_state": MultiDOFJointTrajectory, "cmd_position": PoseStamped}


class GuardianNode(Node):
    """The guardian (see the module docstring)."""

    def __init__(self, **kwargs):
        super().__init__("guardian_node", **kwargs)
        self.config = self._read_config()
        drones = self.config.drones or self._scenario_drones()
        self.watch = SilenceWatch(drones, self.config.silence_timeout_s,
                                  self.config.heartbeat_timeout_s,
                                  check_period_s=1.0 / self.config.check_rate_hz)
        self.handovers = []
        # the commander's services each hand-over needs, per drone: reported once they
        # answer (the guardian cannot hand a drone over before)
        self._needed = ["notify_setpoints_stop"] + (["land"] if self.config.action == "land"
                                                    else [])
        self.services_ready = {d: False for d in drones}
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        try:
            types = _setpoint_types(self.config.command_interface)
        except ImportError as err:
            raise GuardianConfigError("command_interface", f"crazyswarm2 needs "
                                      f"crazyflie_interfaces (source your Crazyswarm2 "
                                      f"workspace): {err}") from None
        self._subs = [self.create_subscription(
            cls, f"/{d}/{suffix}", lambda _m, d=d: self.watch.saw_setpoint(d, self._t()),
            _RELIABLE_1) for d in drones for suffix, cls in types.items()]
        self._subs.append(self.create_subscription(String, "/planner/status",
                                                   self._on_status, 10))
        self._hl_clients = {d: hl.HighLevelClient(self, d, self.config.command_interface)
                           for d in drones}    # not _clients: rclpy Node keeps its own
        self._status_pub = self.create_publisher(String, "/guardian/status", 10)
        self._timer = self.create_timer(1.0 / self.config.check_rate_hz, self._check,
                                        clock=self._steady)
        self.get_logger().info(
            f"guarding {drones}: hand over after {self.config.silence_timeout_s:g} s without "
            f"setpoints or {self.config.heartbeat_timeout_s:g} s without /planner/status, "
            f"then {self.config.action} ({self.config.command_interface} services)")

    def _read_config(self) -> GuardianConfig:
        values = {}
        for f in fields(GuardianConfig):
            default = f.default if f.default is not MISSING else f.default_factory()
            self.declare_parameter(f.name, default, ParameterDescriptor(
                description=f.metadata["doc"], read_only=True, dynamic_typing=True))
            value = self.get_parameter(f.name).value
            values[f.name] = default if value is None else value
        from potgame_shared.ros.parameters import unknown_parameter_error
        unknown = unknown_parameter_error(self)
        if unknown:
            raise GuardianConfigError(*unknown)
        return GuardianConfig(**values).validate()

    def _scenario_drones(self):
        from potgame_shared.ros.share import default_scenario_path
        spec = load_scenario(self.config.scenario or default_scenario_path())
        names = [a.name for a in spec.drones]
        if not names:
            raise GuardianConfigError("scenario", f"{spec.source} has no drone to guard")
        return names

    def _on_status(self, msg) -> None:
        """The planner's heartbeat; drones it reports handed over itself are not guarded."""
        self.watch.saw_heartbeat(self._t())
        try:
            status = json.loads(msg.data)
            if status.get("lifecycle") not in _OWN_HANDOVER:
                return
            for call in status.get("lifecycle_calls", []):
                if (call.get("service") in ("notify_setpoints_stop", "land")
                        and call.get("outcome") == "accepted"):
                    self.watch.handed_over(call.get("drone"))
        except (ValueError, AttributeError, TypeError):
            return                  # a heartbeat all the same

    def _t(self) -> float:
        return self._steady.now().nanoseconds * 1e-9

    def _check(self) -> None:
        t = self._t()
        stalls = len(self.watch.stalls)
        for drone, reason in self.watch.due(t).items():
            self._hand_over(drone, reason, t)
        if len(self.watch.stalls) > stalls:
            self.get_logger().warning(
                f"this node stood still for {self.watch.stalls[-1][1]:.3f} s; silences are "
                f"judged again after {SETTLE_S:g} s, once the setpoints sent meanwhile arrived",
                throttle_duration_sec=1.0)
            self._publish()
        waiting = [d for d, ok in self.services_ready.items() if not ok]
        ready = [d for d in waiting
                 if all(self._hl_clients[d].ready(k) for k in self._needed)]
        if ready:
            self.services_ready.update({d: True for d in ready})
            self.get_logger().info(f"hand-over services ({', '.join(self._needed)}) answer "
                                   f"for {', '.join(ready)}")
            self._publish()

    def _hand_over(self, drone: str, reason: str, t: float) -> None:
        last = self.watch.last_setpoint[drone]
        record = {"drone": drone, "reason": reason, "t": round(t, 4),
                  "silence_s": None if last is None else round(t - last, 4),
                  "action": self.config.action, "calls": {}}
        self.handovers.append(record)
        client = self._hl_clients[drone]
        requests = [hl.HighLevelRequest("notify_setpoints_stop", remain_valid_ms=0)]
        if self.config.action == "land":
            requests.append(hl.HighLevelRequest("land", height=self.config.land_height_m,
                                                duration_s=self.config.land_duration_s))
        self.get_logger().warning(f"{drone}: {reason}: notify_setpoints_stop"
                                  f"{', then land' if self.config.action == 'land' else ''}")
        for req in requests:
            if not client.ready(req.kind):
                record["calls"][req.kind] = "no server"
                continue
            record["calls"][req.kind] = "sent"
            client.call(req).add_done_callback(
                lambda fut, k=req.kind, r=record: self._on_reply(r, k, fut))
        self._publish()

    def _on_reply(self, record, kind, fut) -> None:
        try:
            ok, reason = hl.read_response(fut.result())
        except Exception as err:          # the server went away mid-call
            ok, reason = False, str(err)
        record["calls"][kind] = "accepted" if ok else f"refused: {reason}"
        self._publish()

    def _publish(self) -> None:
        self._status_pub.publish(String(data=json.dumps({
            "handovers": self.handovers,
            "stall_count": len(self.watch.stalls),
            "longest_stall_s": round(max((g for _, g in self.watch.stalls), default=0.0), 4),
            "recent_stalls": [{"t": round(t, 4), "gap_s": round(g, 4)}
                              for t, g in self.watch.stalls[-_RECENT_STALLS:]],
            "services_ready": self.services_ready})))


def main(args=None) -> int:
    """Run the guardian until Ctrl-C; 0, or 2 on bad configuration."""
    os.environ.setdefault("FASTDDS_BUILTIN_TRANSPORTS", "UDPv4")    # module docstring
    rclpy.init(args=args)
    node, code = None, EXIT_OK
    try:
        node = GuardianNode()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (GuardianConfigError, ScenarioError) as err:
        print(f"guardian_node: bad configuration: {err}", file=sys.stderr)
        code = EXIT_CONFIG
    finally:
        try:
            if node is not None:
                node.destroy_node()
            rclpy.try_shutdown()
        except KeyboardInterrupt:       # a second Ctrl-C while shutting down
            pass
    return code


if __name__ == "__main__":
    sys.exit(main())
