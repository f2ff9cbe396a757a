"""High-level commander services: requests survive the stand-in encoding, bad ones are refused."""
import os
import threading
import time

import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor

from potgame_shared.ros import highlevel as hl

DOMAIN_ID = 40 + (os.getpid() + 7) % 20

REQUESTS = [
    hl.HighLevelRequest("takeoff", height=0.6, duration_s=2.5),
    hl.HighLevelRequest("land", height=0.0, duration_s=3.0, group_mask=2),
    hl.HighLevelRequest("go_to", goal=(1.0, -2.0, 0.7), yaw=0.5, relative=True, duration_s=4.0),
    hl.HighLevelRequest("notify_setpoints_stop", remain_valid_ms=100),
]


@pytest.mark.parametrize("req", REQUESTS, ids=lambda r: r.kind)
def test_standin_round_trip(req):
    srv = hl.service_type(req.kind, "standard")
    assert hl.from_ros(req.kind, hl.to_ros(req, srv)) == req


@pytest.mark.parametrize("kind,params,match", [
    ("takeoff", {"height": 0.5}, "duration must be > 0"),
    ("land", {"height": -1.0, "duration": 2.0}, "height must be >= 0"),
    ("go_to", {"goal": (1.0, 2.0), "duration": 1.0}, "malformed"),
    ("takeoff", {"height": 0.5, "duration": 2.0, "speed": 3.0}, "unknown field"),
    ("notify_setpoints_stop", {"remain_valid_millisecs": 1.5}, "must be an integer"),
])
def test_bad_requests_are_refused_with_a_reason(kind, params, match):
    srv = hl.service_type(kind, "standard")
    request = srv.Request()
    request.parameters = [hl._param(k, v) for k, v in params.items()]
    with pytest.raises(ValueError, match=match):
        hl.from_ros(kind, request)


def test_real_types_need_crazyswarm2():
    try:
        import crazyflie_interfaces  # noqa: F401
    except ImportError:
        with pytest.raises(ImportError):
            hl.service_type("takeoff", "crazyswarm2")
    else:
        assert hl.service_type("takeoff", "crazyswarm2").__name__ == "Takeoff"


def test_serve_and_call_over_ros():
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=DOMAIN_ID)
    received = []
    try:
        server = rclpy.create_node("hl_server", context=ctx)
        client_node = rclpy.create_node("hl_client", context=ctx)
        hl.serve(server, "cf1", "land", "standard",
                 lambda drone, req: (received.append((drone, req)) or True, "landing"))
        client = hl.HighLevelClient(client_node, "cf1", "standard")
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(server)
        ex.add_node(client_node)
        threading.Thread(target=ex.spin, daemon=True).start()
        deadline = time.monotonic() + 10
        while not client.ready("land") and time.monotonic() < deadline:
            time.sleep(0.05)
        fut = client.call(hl.HighLevelRequest("land", height=0.0, duration_s=2.0))
        while not fut.done() and time.monotonic() < deadline:
            time.sleep(0.02)
        assert hl.read_response(fut.result()) == (True, "landing")
        assert received == [("cf1", hl.HighLevelRequest("land", duration_s=2.0))]
        # a malformed request never reaches the handler
        bad = hl.service_type("land", "standard").Request()
        fut = client._clients["land"].call_async(bad)
        while not fut.done() and time.monotonic() < deadline:
            time.sleep(0.02)
        ok, reason = hl.read_response(fut.result())
        assert not ok and "duration must be > 0" in reason and len(received) == 1
        with pytest.raises(ValueError):
            client.call(hl.HighLevelRequest("takeoff", height=float("nan"), duration_s=1.0))
        ex.shutdown(timeout_sec=2)
    finally:
        rclpy.try_shutdown(context=ctx)
