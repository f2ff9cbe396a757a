"""``potgame animate``: a recording becomes a GIF with one frame per 1/fps s of sim time."""
import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped, Point
from nav_msgs.msg import Path as PathMsg
from PIL import Image
from rclpy.serialization import serialize_message
from visualization_msgs.msg import Marker, MarkerArray

from potgame_shared.animation import AnimationError, animate, load_recording, main
from potgame_shared.recording import McapRecorder

POSE = "geometry_msgs/msg/PoseStamped"


def _stamp(msg, t):
    msg.header.frame_id = "world"
    msg.header.stamp.sec, msg.header.stamp.nanosec = int(t), int(round((t % 1) * 1e9))


def _write_flight(path, duration=2.0):
    """Two drones on a rod flying +x past a person walking -y, with planner markers."""
    with McapRecorder(path) as rec:
        rec.add_topic("/cf1/plan", "nav_msgs/msg/Path")
        rec.write("/cf1/plan", "nav_msgs/msg/Path", serialize_message(PathMsg()), 1)
        for k in range(int(duration * 100) + 1):
            t = 0.01 * k
            for name, xyz in (("cf1", (t, 0.25, 1.0)), ("cf2", (t, -0.25, 1.0)),
                              ("h1", (1.0, 2.0 - t, 1.0))):
                m = PoseStamped()
                _stamp(m, t)
                m.pose.position.x, m.pose.position.y, m.pose.position.z = map(float, xyz)
                m.pose.orientation.w = 1.0
                rec.write(f"/{name}/pose", POSE, serialize_message(m), int(t * 1e9) + 10)
            if k % 10 == 0:
                arr = MarkerArray()
                for ns, r in (("keepout", 0.632), ("keepout_margin", 0.782)):
                    c = Marker()
                    _stamp(c, t)
                    c.ns, c.type = ns, Marker.CYLINDER
                    c.pose.position.x, c.pose.position.y = 1.0, 2.0 - t
                    c.scale.x = c.scale.y = 2 * r
                    arr.markers.append(c)
                rod = Marker()
                _stamp(rod, t)
                rod.ns, rod.type = "rod", Marker.LINE_LIST
                rod.points = [Point(x=t, y=0.25, z=1.0), Point(x=t, y=-0.25, z=1.0)]
                arr.markers.append(rod)
                rec.write("/planner/markers", "visualization_msgs/msg/MarkerArray",
                          serialize_message(arr), int(t * 1e9) + 20)


def test_recording_is_read_back_into_tracks_and_markers(tmp_path):
    _write_flight(tmp_path / "f.mcap")
    rec = load_recording(tmp_path / "f.mcap")
    assert rec.drones == ["cf1"] and "h1" in rec.people and "cf2" in rec.people
    np.testing.assert_allclose(rec.position("cf1", 1.005), [1.005, 0.25, 1.0], atol=1e-9)
    frame = rec.markers_at(1.05)
    assert frame.keepout == [pytest.approx((1.0, 1.0, 0.632))]
    assert len(frame.rods) == 1 and frame.keepout_margin[0][2] == pytest.approx(0.782)


def test_gif_has_a_frame_per_step_of_sim_time(tmp_path):
    _write_flight(tmp_path / "f.mcap", duration=2.0)
    out = animate(load_recording(tmp_path / "f.mcap"), tmp_path / "f.gif", fps=5,
                  side_view=True)
    with Image.open(out) as gif:
        assert gif.n_frames == 11               # 0.0, 0.2, ..., 2.0 s
        assert gif.size[0] > 300 and gif.size[1] > 300
        # real time: 5 frames per second of sim time -> 200 ms per frame
        assert gif.info["duration"] == pytest.approx(200, abs=10)


def test_cli_bad_input_is_one_line(tmp_path, capsys):
    assert main([str(tmp_path / "missing.mcap"), "-o", str(tmp_path / "x.gif")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "no such file" in err
    (tmp_path / "junk.mcap").write_bytes(b"not an mcap file")
    assert main([str(tmp_path / "junk.mcap"), "-o", str(tmp_path / "x.gif")]) == 2
    assert "not a readable MCAP" in capsys.readouterr().err
    assert main([str(tmp_path / "junk.mcap"), "-o", str(tmp_path / "x.png")]) == 2
    assert not (tmp_path / "x.gif").exists()
    with pytest.raises(AnimationError):
        load_recording(tmp_path / "junk.mcap")
