"""rosbag2-compatible MCAP recordings, written without a ROS graph.

:class:`McapRecorder` writes serialized ROS 2 messages (CDR bytes, e.g. from
``rclpy.serialization.serialize_message`` or a raw subscription) into one
``.mcap`` file the way rosbag2's MCAP storage plugin does: profile ``ros2``,
one schema per message type in the ``ros2msg`` encoding (the full
definition text with its dependencies embedded, so readers such as Foxglove
or ``ros2 bag play`` need no message packages), one channel per topic with
``cdr`` message encoding and the publisher's QoS as
``offered_qos_profiles`` metadata.  The file is written by the ``mcap``
library; the definition texts come from ``rosbags``' ROS 2 Jazzy type store.

Nothing half-written is left behind: the file is written under a temporary
name next to the target and renamed on :meth:`McapRecorder.close`; an
existing file at the target is never overwritten (:class:`RecordingError`).

Times are integer nanoseconds.  ``log_time`` is when the recorder received a
message (what ``ros2 bag play`` replays by), ``publish_time`` the message's
header stamp when it has one (sim time in the closed loop), else the log time.
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import Dict, Mapping, Tuple

import yaml
from mcap.writer import CompressionType, Writer

ROS_DISTRO = "jazzy"


class RecordingError(RuntimeError):
    """A recording cannot be written (target exists, unknown message type, closed)."""


def _typestore():
    from rosbags.typesys import Stores, get_typestore
    return get_typestore(Stores.ROS2_JAZZY)


def qos_metadata(reliable: bool, depth: int = 10, transient_local: bool = False) -> str:
    """``offered_qos_profiles`` text as rosbag2 (Jazzy) stores it for one publisher.

    ``ros2 bag play`` republishes each topic with this QoS.  Infinite
    durations are written as rosbag2 writes them.
    """
    infinite = {"sec": 9223372036, "nsec": 854775807}
    profile = {"history": "keep_last", "depth": int(depth),
               "reliability": "reliable" if reliable else "best_effort",
               "durability": "transient_local" if transient_local else "volatile",
               "deadline": dict(infinite), "lifespan": dict(infinite),
               "liveliness": "automatic", "liveliness_lease_duration": dict(infinite),
               "avoid_ros_namespace_conventions": False}
    return yaml.safe_dump([profile], sort_keys=False).strip()


class McapRecorder:
    """Write ROS 2 messages into one rosbag2-compatible ``.mcap`` file.

    Parameters
    ----------
    path : str or Path
        Target file (``.mcap``); must not exist yet.

    Attributes
    ----------
    counts : dict topic -> int
        Messages written per topic.
    """

    def __init__(self, path):
        self.path = Path(path)
        if self.path.exists():
            raise RecordingError(f"{self.path} exists already: not overwriting it")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._tmp = self.path.with_name(f".{self.path.name}.{os.getpid()}.part")
        self._stream = open(self._tmp, "wb")
        self._writer = Writer(self._stream, compression=CompressionType.ZSTD)
        self._writer.start(profile="ros2", library="potgame")
        self._store = _typestore()
        self._schemas: Dict[str, int] = {}
        self._channels: Dict[Tuple[str, str], int] = {}
        self.counts: Dict[str, int] = {}
        self._closed = False

    def _schema(self, msgtype: str) -> int:
        if msgtype not in self._schemas:
            if msgtype not in self._store.types:
                raise RecordingError(f"message type {msgtype!r} is not a ROS 2 {ROS_DISTRO} "
                                     f"type known to the recorder")
            text, _ = self._store.generate_msgdef(msgtype, ros_version=2)
            self._schemas[msgtype] = self._writer.register_schema(
                name=msgtype, encoding="ros2msg", data=text.encode())
        return self._schemas[msgtype]

    def add_topic(self, topic: str, msgtype: str, qos: str | None = None) -> None:
        """Register ``topic`` with type ``msgtype`` (``pkg/msg/Type``) before its messages.

        ``qos``: ``offered_qos_profiles`` text (:func:`qos_metadata`); default reliable.
        """
        if self._closed:
            raise RecordingError("the recording is closed")
        key = (topic, msgtype)
        if key in self._channels:
            return
        metadata: Mapping[str, str] = {
            "offered_qos_profiles": qos if qos is not None else qos_metadata(True)}
        self._channels[key] = self._writer.register_channel(
            topic=topic, message_encoding="cdr", schema_id=self._schema(msgtype),
            metadata=dict(metadata))
        self.counts.setdefault(topic, 0)

    def write(self, topic: str, msgtype: str, data: bytes, log_time_ns: int,
              publish_time_ns: int | None = None) -> None:
        """Append one serialized (CDR) message of a registered (or new) topic."""
        if self._closed:
            raise RecordingError("the recording is closed")
        if (topic, msgtype) not in self._channels:
            self.add_topic(topic, msgtype)
        log_time_ns = int(log_time_ns)
        self._writer.add_message(
            channel_id=self._channels[(topic, msgtype)], log_time=log_time_ns,
            data=bytes(data),
            publish_time=log_time_ns if publish_time_ns is None else int(publish_time_ns),
            sequence=self.counts[topic])
        self.counts[topic] += 1

    def close(self) -> Path:
        """Finish the file and move it to :attr:`path`; returns the path."""
        if self._closed:
            return self.path
        self._closed = True
        self._writer.finish()
        self._stream.close()
        if self.path.exists():
            self._tmp.unlink()
            raise RecordingError(f"{self.path} appeared while recording: not overwriting it; "
                                 f"nothing written")
        os.replace(self._tmp, self.path)
        return self.path

    def abort(self) -> None:
        """Drop the recording (nothing is left on disk)."""
        if not self._closed:
            self._closed = True
            self._stream.close()
        self._tmp.unlink(missing_ok=True)

    def __enter__(self) -> "McapRecorder":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.close()
        else:
            self.abort()
