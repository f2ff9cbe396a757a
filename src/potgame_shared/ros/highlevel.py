"""Crazyswarm2's high-level commander services, as client and server adapters.

Per drone ``/<cf>/<service>`` and for every drone ``/all/<service>``, with
the services a Crazyswarm2 server offers (reference.md):

=========================  ==========================================  =====================
service                    request fields                              effect on a Crazyflie
=========================  ==========================================  =====================
``takeoff``                group_mask, height (m), duration (s)        climb to ``height``
``land``                   group_mask, height (m), duration (s)        descend to ``height``, motors off
``go_to``                  group_mask, relative, goal (m), yaw (rad),  fly to ``goal``
                           duration (s)
``notify_setpoints_stop``  group_mask, remain_valid_millisecs          streaming ends: the last
                                                                       setpoint stays valid that
                                                                       long, then the high-level
                                                                       commander holds position
=========================  ==========================================  =====================

Types.  With ``interface="crazyswarm2"`` the real ``crazyflie_interfaces/srv``
types (``Takeoff``, ``Land``, ``GoTo``, ``NotifySetpointsStop``; durations as
``builtin_interfaces/Duration``, GoTo's yaw in radians as the server passes
it on) -- that package comes from a sourced Crazyswarm2 workspace.  With
``interface="standard"`` (this project's simulator; no extra package) every
service is an ``rcl_interfaces/srv/SetParameters`` *stand-in* whose
parameters carry the real request's fields under the same names (``height``
a double, ``duration`` a double in s, ``goal`` a double array ``[x, y, z]``,
``relative`` a bool, ``group_mask`` and ``remain_valid_millisecs``
integers); its response reports ``successful`` and a ``reason`` per call,
which the real (empty) responses cannot.

:class:`HighLevelRequest` is the ROS-free form both sides use.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Tuple

SERVICES = ("takeoff", "land", "go_to", "notify_setpoints_stop")
INTERFACES = ("standard", "crazyswarm2")
ALL = "all"
"""Namespace of the broadcast services (``/all/land``)."""

_KIND_WORDS = {bool: "true or false", int: "an integer", float: "a number",
               tuple: "a list of numbers"}
_CF_TYPES = {"takeoff": "Takeoff", "land": "Land", "go_to": "GoTo",
             "notify_setpoints_stop": "NotifySetpointsStop"}


@dataclass(frozen=True)
class HighLevelRequest:
    """One high-level command (units SI, world frame ENU).

    Attributes
    ----------
    kind : str
        One of :data:`SERVICES`.
    height : float
        takeoff/land: target height (m).
    duration_s : float
        takeoff/land/go_to: time to complete (s).
    goal : tuple of float, shape (3,)
        go_to: target position (m), absolute or ``relative`` to the current one.
    yaw : float
        go_to: target yaw (rad).
    relative : bool
        go_to: ``goal`` is an offset.
    remain_valid_ms : int
        notify_setpoints_stop: how long the last streamed setpoint stays valid (ms).
    group_mask : int
        Crazyswarm2 group mask (0 = all groups).
    """

    kind: str
    height: float = 0.0
    duration_s: float = 0.0
    goal: tuple = (0.0, 0.0, 0.0)
    yaw: float = 0.0
    relative: bool = False
    remain_valid_ms: int = 0
    group_mask: int = 0

    def problem(self) -> str:
        """Why this request is invalid, or ``""``."""
        if self.kind not in SERVICES:
            return f"unknown service {self.kind!r} (expected one of {', '.join(SERVICES)})"
        nums = [self.height, self.duration_s, self.yaw, *self.goal]
        if len(self.goal) != 3 or not all(math.isfinite(float(v)) for v in nums):
            return "non-finite or malformed number"
        if self.kind in ("takeoff", "land", "go_to") and self.duration_s <= 0:
            return f"{self.kind}: duration must be > 0 s, got {self.duration_s:g}"
        if self.kind in ("takeoff", "land") and self.height < 0:
            return f"{self.kind}: height must be >= 0 m, got {self.height:g}"
        if self.remain_valid_ms < 0 or not 0 <= self.group_mask <= 255:
            return "remain_valid_millisecs must be >= 0 and group_mask in 0..255"
        return ""


def service_name(drone: str, kind: str) -> str:
    """``/<drone>/<kind>`` (``drone`` may be :data:`ALL`)."""
    return f"/{drone}/{kind}"


def service_type(kind: str, interface: str):
    """The ROS service class of ``kind`` for ``interface`` (ImportError if unavailable)."""
    if kind not in SERVICES:
        raise ValueError(f"unknown service {kind!r}")
    if interface == "crazyswarm2":
        import crazyflie_interfaces.srv as cf_srv
        return getattr(cf_srv, _CF_TYPES[kind])
    if interface != "standard":
        raise ValueError(f"interface must be one of {', '.join(INTERFACES)}, got {interface!r}")
    from rcl_interfaces.srv import SetParameters
    return SetParameters


def _is_standin(srv_type) -> bool:
    return srv_type.__name__ == "SetParameters"


# ------------------------------------------------------------------ encoding
def _param(name, value):
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    v = ParameterValue()
    if isinstance(value, bool):
        v.type, v.bool_value = ParameterType.PARAMETER_BOOL, value
    elif isinstance(value, int):
        v.type, v.integer_value = ParameterType.PARAMETER_INTEGER, value
    elif isinstance(value, float):
        v.type, v.double_value = ParameterType.PARAMETER_DOUBLE, value
    else:
        v.type, v.double_array_value = ParameterType.PARAMETER_DOUBLE_ARRAY, [float(x)
                                                                             for x in value]
    return Parameter(name=name, value=v)


def _fields(req: HighLevelRequest) -> dict:
    if req.kind in ("takeoff", "land"):
        return {"group_mask": req.group_mask, "height": float(req.height),
                "duration": float(req.duration_s)}
    if req.kind == "go_to":
        return {"group_mask": req.group_mask, "relative": bool(req.relative),
                "goal": tuple(float(v) for v in req.goal), "yaw": float(req.yaw),
                "duration": float(req.duration_s)}
    return {"group_mask": req.group_mask, "remain_valid_millisecs": int(req.remain_valid_ms)}


def _duration(seconds: float):
    from builtin_interfaces.msg import Duration
    sec = int(math.floor(seconds))
    return Duration(sec=sec, nanosec=int(round((seconds - sec) * 1e9)) % 1_000_000_000)


def to_ros(req: HighLevelRequest, srv_type):
    """The ROS request of ``srv_type`` (real or stand-in) carrying ``req``."""
    out = srv_type.Request()
    fields = _fields(req)
    if _is_standin(srv_type):
        out.parameters = [_param(k, v) for k, v in fields.items()]
        return out
    out.group_mask = int(req.group_mask)
    if req.kind in ("takeoff", "land"):
        out.height, out.duration = float(req.height), _duration(req.duration_s)
    elif req.kind == "go_to":
        out.relative = bool(req.relative)
        out.goal.x, out.goal.y, out.goal.z = (float(v) for v in req.goal)
        out.yaw, out.duration = float(req.yaw), _duration(req.duration_s)
    else:
        out.remain_valid_millisecs = int(req.remain_valid_ms)
    return out


def from_ros(kind: str, ros_request) -> HighLevelRequest:
    """Decode a received request (real or stand-in) of service ``kind``.

    Raises
    ------
    ValueError
        Unknown or missing fields, wrong types, invalid values; the message says which.
    """
    if hasattr(ros_request, "parameters"):
        from rcl_interfaces.msg import ParameterType as T
        got = {}
        for p in ros_request.parameters:
            v = p.value
            got[p.name] = {T.PARAMETER_BOOL: lambda: v.bool_value,
                           T.PARAMETER_INTEGER: lambda: v.integer_value,
                           T.PARAMETER_DOUBLE: lambda: v.double_value,
                           T.PARAMETER_DOUBLE_ARRAY: lambda: tuple(v.double_array_value),
                           }.get(v.type, lambda: None)()
        expected = _fields(HighLevelRequest(kind))
        unknown = sorted(set(got) - set(expected))
        if unknown:
            raise ValueError(f"{kind}: unknown field(s) {', '.join(unknown)} "
                             f"(expected {', '.join(expected)})")
        for name, default in expected.items():
            value = got.get(name, default)
            if value is None or type(value) is not type(default) and not (
                    isinstance(default, float) and type(value) is int):
                raise ValueError(f"{kind}: field {name!r} must be "
                                 f"{_KIND_WORDS[type(default)]}, got {value!r}")
            got[name] = value
        req = HighLevelRequest(
            kind, height=float(got.get("height", 0.0)),
            duration_s=float(got.get("duration", 0.0)),
            goal=tuple(got.get("goal", (0.0, 0.0, 0.0))), yaw=float(got.get("yaw", 0.0)),
            relative=bool(got.get("relative", False)),
            remain_valid_ms=int(got.get("remain_valid_millisecs", 0)),
            group_mask=int(got.get("group_mask", 0)))
    else:
        r = ros_request
        dur = getattr(r, "duration", None)
        seconds = 0.0 if dur is None else dur.sec + 1e-9 * dur.nanosec
        goal = getattr(r, "goal", None)
        req = HighLevelRequest(
            kind, height=float(getattr(r, "height", 0.0)), duration_s=seconds,
            goal=(0.0, 0.0, 0.0) if goal is None else (goal.x, goal.y, goal.z),
            yaw=float(getattr(r, "yaw", 0.0)), relative=bool(getattr(r, "relative", False)),
            remain_valid_ms=int(getattr(r, "remain_valid_millisecs", 0)),
            group_mask=int(getattr(r, "group_mask", 0)))
    problem = req.problem()
    if problem:
        raise ValueError(problem)
    return req


def fill_response(response, ok: bool, reason: str):
    """Report the outcome in a stand-in response (real responses are empty)."""
    if hasattr(response, "results"):
        from rcl_interfaces.msg import SetParametersResult
        response.results = [SetParametersResult(successful=bool(ok), reason=str(reason))]
    return response


def read_response(response) -> Tuple[bool, str]:
    """``(ok, reason)`` of a response; a real (empty) response means accepted."""
    results = getattr(response, "results", None)
    if results is None:
        return True, ""
    if not results:
        return False, "empty response"
    return bool(results[0].successful), str(results[0].reason)


def serve(node, drone: str, kind: str, interface: str,
          handler: Callable[[str, HighLevelRequest], Tuple[bool, str]], callback_group=None):
    """Offer ``/<drone>/<kind>`` on ``node``; ``handler(drone, request) -> (ok, reason)``.

    Malformed requests are answered with ``ok = False`` and the reason (stand-in)
    without calling the handler.
    """
    srv_type = service_type(kind, interface)

    def callback(request, response):
        try:
            req = from_ros(kind, request)
        except ValueError as err:
            return fill_response(response, False, str(err))
        ok, reason = handler(drone, req)
        return fill_response(response, ok, reason)

    return node.create_service(srv_type, service_name(drone, kind), callback,
                               callback_group=callback_group)


class HighLevelClient:
    """Call the high-level services of one drone (or ``all``) from ``node``.

    Calls are asynchronous (``call`` returns an rclpy Future resolving to the
    response); the caller's executor must be spinning ``node``.
    """

    def __init__(self, node, drone: str, interface: str, callback_group=None):
        self.node, self.drone, self.interface = node, drone, interface
        self._clients = {k: node.create_client(service_type(k, interface),
                                               service_name(drone, k),
                                               callback_group=callback_group)
                         for k in SERVICES}

    def ready(self, kind: str) -> bool:
        """The service has a server right now."""
        return self._clients[kind].service_is_ready()

    def call(self, req: HighLevelRequest):
        """Send ``req``; returns the rclpy Future of the response.

        Raises
        ------
        ValueError
            ``req`` is invalid (nothing is sent).
        """
        problem = req.problem()
        if problem:
            raise ValueError(problem)
        client = self._clients[req.kind]
        return client.call_async(to_ros(req, client.srv_type))
