"""Record every topic of a ROS graph into an MCAP file (``ros2 bag record -a`` in-process).

:class:`TopicRecorder` runs on a node the caller owns and spins: every
``discover_period_s`` it looks for new topics, subscribes each with a *raw*
subscription (the CDR bytes are written as received, never decoded and
re-encoded) and a QoS compatible with its publishers (best effort when any
publisher is best effort, e.g. poses with sensor-data QoS; reliable
otherwise; a topic is subscribed once it has a publisher), and hands each
message to a
:class:`~potgame_shared.recording.McapRecorder`.  Topics whose type the
recorder does not know (e.g. ``crazyflie_interfaces`` from a user's
workspace) are skipped and listed in :attr:`TopicRecorder.skipped`.
Topics that must be recorded from their very first message can be
subscribed in advance with :meth:`TopicRecorder.expect`.
"""
from __future__ import annotations

import importlib
import threading
import time
from typing import Callable, Dict, Iterable, Mapping, Optional, Tuple

from rclpy.node import Node
from rclpy.serialization import deserialize_message
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy)

from ..recording import McapRecorder, RecordingError, qos_metadata

DEFAULT_EXCLUDE = ("/parameter_events",)


def message_class(type_name: str):
    """The Python class of ``pkg/msg/Type`` (ImportError/AttributeError if absent)."""
    package, kind, name = type_name.split("/")
    return getattr(importlib.import_module(f"{package}.{kind}"), name)


class TopicRecorder:
    """Subscribe every topic of the graph and write it to ``recorder``.

    Parameters
    ----------
    node : rclpy.node.Node
        Spun by the caller (its executor thread runs the callbacks).
    recorder : McapRecorder
    exclude : iterable of str
        Topic names not to record.
    discover_period_s : float
        Wall period of the topic discovery timer (s).
    taps : mapping topic -> (message class, callable), optional
        Also hand each recorded message of these topics, deserialised from
        the bytes recorded, to its callable: a caller that needs some topics
        decoded (a summary) needs no second DDS reader for them.  A message
        that is not of the class is not handed on.

    Attributes
    ----------
    skipped : dict topic -> str
        Topics not recorded and why.
    """

    def __init__(self, node: Node, recorder: McapRecorder,
                 exclude: Iterable[str] = DEFAULT_EXCLUDE, discover_period_s: float = 0.5,
                 taps: Optional[Mapping[str, Tuple[type, Callable]]] = None):
        self.node = node
        self.taps = dict(taps or {})
        self.recorder = recorder
        self.exclude = set(exclude)
        self.skipped: Dict[str, str] = {}
        self._subs: Dict[str, object] = {}
        self._lock = threading.Lock()
        self._open = True
        self._timer = node.create_timer(discover_period_s, self.discover)
        self.discover()

    def discover(self) -> None:
        """Subscribe topics whose publishers appeared since the last call.

        A topic known only from subscriptions (e.g. the caller's own, before
        the publisher starts) waits: its QoS is chosen from its publishers.
        """
        for topic, types in self.node.get_topic_names_and_types():
            if topic in self._subs or topic in self.exclude or topic in self.skipped:
                continue
            if not self.node.count_publishers(topic):
                continue
            if len(types) != 1:
                self.skipped[topic] = f"several types {types}"
                continue
            self._subscribe(topic, types[0])

    def expect(self, topic: str, type_name: str, reliable: bool, depth: int = 10) -> None:
        """Record ``topic`` from now on, before its publisher exists.

        For topics whose publishers start later and must be recorded from
        their first message: discovery alone subscribes only once the
        publisher is seen (up to ``discover_period_s`` plus a discovery
        round later).  ``reliable`` and ``depth`` are the QoS the publisher
        will offer (they are stored as its ``offered_qos_profiles``); a
        subscription for a reliable topic is reliable, else best effort.
        """
        if topic not in self._subs and topic not in self.exclude:
            self._subscribe(topic, type_name, (reliable, depth, False))

    def _subscribe(self, topic: str, type_name: str, offered=None) -> None:
        """Subscribe ``topic``; ``offered`` = (reliable, depth, transient_local) or
        None: the QoS its publishers offer now."""
        if offered is None:
            infos = self.node.get_publishers_info_by_topic(topic)
            # best effort if any publisher is (a reliable request would not match it);
            # transient local only if all are
            offered = (
                not any(i.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT
                        for i in infos),
                max(1, infos[0].qos_profile.depth) if infos else 10,
                bool(infos) and all(i.qos_profile.durability ==
                                    DurabilityPolicy.TRANSIENT_LOCAL for i in infos))
        reliable, depth, latched = offered
        try:
            cls = message_class(type_name)
            self.recorder.add_topic(topic, type_name, qos_metadata(reliable, depth, latched))
        except (ImportError, AttributeError, ValueError, RecordingError) as err:
            self.skipped[topic] = str(err)
            return
        qos = QoSProfile(
            history=HistoryPolicy.KEEP_LAST, depth=100,
            reliability=ReliabilityPolicy.RELIABLE if reliable
            else ReliabilityPolicy.BEST_EFFORT,
            durability=DurabilityPolicy.TRANSIENT_LOCAL if latched
            else DurabilityPolicy.VOLATILE)
        self._subs[topic] = self.node.create_subscription(
            cls, topic, lambda data, t=topic, n=type_name: self._on_message(t, n, data),
            qos, raw=True)

    def _on_message(self, topic: str, type_name: str, data: bytes) -> None:
        with self._lock:
            if self._open:
                self.recorder.write(topic, type_name, data, time.time_ns())
        tap = self.taps.get(topic)
        if tap is not None:
            try:
                msg = deserialize_message(data, tap[0])
            except Exception:           # not the tap's type: not handed on
                return
            tap[1](msg)

    @property
    def topics(self) -> list:
        """Recorded topic names, sorted."""
        return sorted(self._subs)

    @property
    def subscriptions(self) -> dict:
        """Recorded topic name -> its rclpy subscription (a copy of the mapping)."""
        return dict(self._subs)

    def stop(self) -> None:
        """Stop recording (the subscriptions stay until the node is destroyed)."""
        with self._lock:
            self._open = False
        self._timer.cancel()
