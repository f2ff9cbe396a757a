"""The MCAP recorder: what is written reads back, with an independent decoder.

Messages are serialized by rclpy (the CDR the nodes publish) and written by
:class:`McapRecorder`; they are read back with the ``mcap`` library's ROS 2
decoder, which decodes from the schema text embedded in the file -- so a
wrong definition text or a wrong encoding shows up as wrong values.
"""
import pytest
from geometry_msgs.msg import PoseStamped
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rclpy.serialization import serialize_message
from std_msgs.msg import String
from visualization_msgs.msg import Marker, MarkerArray

from potgame_shared.recording import McapRecorder, RecordingError, qos_metadata


def _pose(t, x):
    m = PoseStamped()
    m.header.frame_id = "world"
    m.header.stamp.sec, m.header.stamp.nanosec = int(t), int(round((t % 1) * 1e9))
    m.pose.position.x, m.pose.position.y, m.pose.position.z = float(x), -1.5, 1.0
    m.pose.orientation.w = 1.0
    return m


def _read(path):
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        header = reader.get_header()
        summary = reader.get_summary()
        msgs = [(c.topic, s.name, s.encoding, c.message_encoding, dict(c.metadata), m.log_time, d)
                for s, c, m, d in reader.iter_decoded_messages()]
    return header, summary, msgs


def test_messages_read_back_with_the_embedded_definitions(tmp_path):
    path = tmp_path / "run.mcap"
    with McapRecorder(path) as rec:
        rec.add_topic("/cf1/pose", "geometry_msgs/msg/PoseStamped", qos_metadata(False, 5))
        for k in range(20):
            rec.write("/cf1/pose", "geometry_msgs/msg/PoseStamped",
                      serialize_message(_pose(0.01 * k, 0.1 * k)), 1_000_000_000 + 10_000_000 * k)
        rec.write("/planner/status", "std_msgs/msg/String",
                  serialize_message(String(data='{"mode": "plan"}')), 1_200_000_000)
        array = MarkerArray()
        m = Marker()
        m.ns, m.type = "keepout", Marker.CYLINDER
        m.scale.x = 1.264
        array.markers.append(m)
        rec.write("/planner/markers", "visualization_msgs/msg/MarkerArray",
                  serialize_message(array), 1_300_000_000)
    assert rec.counts == {"/cf1/pose": 20, "/planner/status": 1, "/planner/markers": 1}
    header, summary, msgs = _read(path)
    assert header.profile == "ros2"
    assert summary.statistics.message_count == 22
    poses = [m for m in msgs if m[0] == "/cf1/pose"]
    assert [round(d.pose.position.x, 9) for *_, d in poses] == [round(0.1 * k, 9)
                                                               for k in range(20)]
    assert poses[3][6].header.frame_id == "world" and poses[3][6].header.stamp.nanosec == 30_000_000
    topic, schema, schema_enc, msg_enc, meta, log_time, _ = poses[0]
    assert (schema, schema_enc, msg_enc) == ("geometry_msgs/msg/PoseStamped", "ros2msg", "cdr")
    assert "reliability: best_effort" in meta["offered_qos_profiles"]
    status = [d for t, *_, d in msgs if t == "/planner/status"]
    assert status[0].data == '{"mode": "plan"}'
    marker = [d for t, *_, d in msgs if t == "/planner/markers"][0]
    assert marker.markers[0].ns == "keepout" and marker.markers[0].scale.x == pytest.approx(1.264)


def test_nothing_half_written_and_nothing_overwritten(tmp_path):
    path = tmp_path / "run.mcap"
    with pytest.raises(ZeroDivisionError):
        with McapRecorder(path) as rec:
            rec.write("/x", "std_msgs/msg/String", serialize_message(String(data="a")), 1)
            1 / 0
    assert list(tmp_path.iterdir()) == []          # aborted: no file, no temporary
    McapRecorder(path).close()
    before = path.read_bytes()
    with pytest.raises(RecordingError, match="exists already"):
        McapRecorder(path)
    assert path.read_bytes() == before


def test_unknown_message_type_is_refused(tmp_path):
    rec = McapRecorder(tmp_path / "run.mcap")
    with pytest.raises(RecordingError, match="crazyflie_interfaces/msg/FullState"):
        rec.add_topic("/cf1/cmd_full_state", "crazyflie_interfaces/msg/FullState")
    rec.abort()
