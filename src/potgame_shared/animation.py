"""A moving picture of a recorded flight: ``potgame animate RECORDING.mcap -o flight.gif``.

Reads a rosbag2 MCAP recording (``make demo`` writes ``out/demo/demo.mcap``)
with the ``mcap`` library's ROS 2 decoder -- no ROS installation needed --
and draws, per frame of sim time, a top view (x-y, world frame, metres) of

- every drone (a body with a ``/<name>/plan`` or ``/<name>/cmd_*`` topic) at
  its recorded ``/<name>/pose``, with its trail and its planned horizon (the
  latest ``drone_plans`` marker of ``/planner/markers``);
- every rod (the ``rod`` markers' segments);
- every person (any other ``/<name>/pose``) with the keep-out cylinder(s)
  the planner published for them (``keepout``: physical radius,
  ``keepout_margin``: with the planner's margin) and their predicted path;
- the time stamp;

and optionally a side view (x-z).  Frames are spaced ``1 / fps`` s of the
poses' header stamps (sim time in the closed loop); the GIF plays at
``fps`` (real time) unless ``speed`` says otherwise.
"""
from __future__ import annotations

import argparse
import re
import sys
from bisect import bisect_right
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, List, Tuple

import numpy as np

_POSE = re.compile(r"^/([^/]+)/pose$")
_DRONE_TOPIC = re.compile(r"^/([^/]+)/(plan|cmd_full_state|cmd_position)$")
MARKER_TOPIC = "/planner/markers"


class AnimationError(ValueError):
    """The recording cannot be animated (missing file, no poses)."""


def _stamp(header) -> float:
    return float(header.stamp.sec) + 1e-9 * float(header.stamp.nanosec)


@dataclass
class MarkerFrame:
    """The planner's markers of one cycle (only what the picture needs).

    Attributes
    ----------
    plans : list of ndarray (k, 3)
        Drone horizons (m, world).
    predictions : list of ndarray (k, 3)
        People's predicted paths.
    rods : list of (ndarray (3,), ndarray (3,))
    keepout, keepout_margin : list of (x, y, radius)
    """

    plans: List[np.ndarray] = field(default_factory=list)
    predictions: List[np.ndarray] = field(default_factory=list)
    rods: List[Tuple[np.ndarray, np.ndarray]] = field(default_factory=list)
    keepout: List[Tuple[float, float, float]] = field(default_factory=list)
    keepout_margin: List[Tuple[float, float, float]] = field(default_factory=list)


@dataclass
class Recording:
    """What a recording holds for the picture.

    Attributes
    ----------
    tracks : dict name -> (ndarray (n,), ndarray (n, 3))
        Header stamps (s) and positions (m, world) of every ``/<name>/pose``.
    drones : list of str
        Bodies that have a plan or setpoint topic; the others are people.
    markers : list of (float, MarkerFrame)
        Marker frames by stamp (s), in time order.
    """

    tracks: Dict[str, Tuple[np.ndarray, np.ndarray]]
    drones: List[str]
    markers: List[Tuple[float, MarkerFrame]]

    @property
    def people(self) -> List[str]:
        return [n for n in self.tracks if n not in self.drones]

    def position(self, name: str, t: float) -> np.ndarray:
        """Position of ``name`` at ``t`` (linear interpolation, held at the ends)."""
        ts, xs = self.tracks[name]
        return np.array([np.interp(t, ts, xs[:, k]) for k in range(3)])

    def markers_at(self, t: float) -> MarkerFrame | None:
        """The newest marker frame stamped at or before ``t`` (within 1 s)."""
        stamps = [s for s, _ in self.markers]
        i = bisect_right(stamps, t) - 1
        if i < 0 or t - stamps[i] > 1.0:
            return None
        return self.markers[i][1]


def _marker_frame(msg) -> MarkerFrame:
    frame = MarkerFrame()
    for m in msg.markers:
        pts = np.array([[p.x, p.y, p.z] for p in m.points]) if m.points else np.zeros((0, 3))
        if m.ns == "drone_plans":
            frame.plans.append(pts)
        elif m.ns == "human_predictions":
            frame.predictions.append(pts)
        elif m.ns == "rod" and len(pts) >= 2:
            frame.rods += [(pts[i], pts[i + 1]) for i in range(0, len(pts) - 1, 2)]
        elif m.ns in ("keepout", "keepout_margin"):
            getattr(frame, m.ns).append((m.pose.position.x, m.pose.position.y,
                                         0.5 * m.scale.x))
    return frame


def load_recording(path) -> Recording:
    """Read poses and planner markers from an MCAP recording.

    Raises
    ------
    AnimationError
        The file is missing, not MCAP, or holds no ``/<name>/pose`` messages.
    """
    from mcap.exceptions import McapError
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    path = Path(path)
    if not path.is_file():
        raise AnimationError(f"{path}: no such file")
    samples: Dict[str, List[Tuple[float, float, float, float]]] = {}
    drones = set()
    markers: List[Tuple[float, MarkerFrame]] = []
    try:
        with open(path, "rb") as f:
            reader = make_reader(f, decoder_factories=[DecoderFactory()])
            summary = reader.get_summary()
            topics = [c.topic for c in summary.channels.values()] if summary else []
            for topic in topics:
                m = _DRONE_TOPIC.match(topic)
                if m:
                    drones.add(m.group(1))
            wanted = [t for t in topics if _POSE.match(t) or t == MARKER_TOPIC]
            for _, channel, _, msg in reader.iter_decoded_messages(topics=wanted):
                if channel.topic == MARKER_TOPIC:
                    if msg.markers:
                        markers.append((_stamp(msg.markers[0].header), _marker_frame(msg)))
                    continue
                name = _POSE.match(channel.topic).group(1)
                p = msg.pose.position
                samples.setdefault(name, []).append((_stamp(msg.header), p.x, p.y, p.z))
    except (McapError, OSError, ValueError) as err:
        raise AnimationError(f"{path}: not a readable MCAP recording ({err})") from None
    if not samples:
        raise AnimationError(f"{path}: no /<name>/pose messages recorded")
    tracks = {}
    for name, rows in sorted(samples.items()):
        a = np.array(sorted(rows))
        tracks[name] = (a[:, 0], a[:, 1:])
    markers.sort(key=lambda x: x[0])
    return Recording(tracks, sorted(d for d in drones if d in tracks), markers)


def _limits(rec: Recording, axes=(0, 1), pad=0.8):
    allp = np.vstack([xs for _, xs in rec.tracks.values()])
    lo, hi = allp[:, axes].min(axis=0) - pad, allp[:, axes].max(axis=0) + pad
    return lo, hi


def animate(rec: Recording, out_path, fps: float = 10.0, speed: float = 1.0,
            side_view: bool = False, trail_s: float = 3.0, max_frames: int = 600) -> Path:
    """Write the flight as a GIF (see the module docstring); returns the path.

    Parameters
    ----------
    fps : float
        Frames per second of sim time.
    speed : float
        Playback speed (2 = twice real time).
    side_view : bool
        Add an x-z view under the top view.
    trail_s : float
        Length of the drawn trail behind every body (s).
    max_frames : int
        Longer flights are drawn with fewer frames per second of sim time.
    """
    out = Path(out_path)
    out.parent.mkdir(parents=True, exist_ok=True)     # before the figure: fail early
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation, PillowWriter
    from matplotlib.patches import Circle

    t0 = min(ts[0] for ts, _ in rec.tracks.values())
    t1 = max(ts[-1] for ts, _ in rec.tracks.values())
    n = int(min(max_frames, max(2, np.floor((t1 - t0) * fps) + 1)))
    times = np.linspace(t0, t1, n)
    frame_dt = (t1 - t0) / max(1, n - 1)

    rows = 2 if side_view else 1
    fig, axes = plt.subplots(rows, 1, figsize=(7, 6.5 if side_view else 5.5), squeeze=False,
                             gridspec_kw={"height_ratios": [3, 1.2]} if side_view else None)
    top = axes[0][0]
    (lo, hi) = _limits(rec)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]

    def draw(i):
        t = times[i]
        top.clear()
        top.set_xlim(lo[0], hi[0])
        top.set_ylim(lo[1], hi[1])
        top.set_aspect("equal")
        top.set_xlabel("x [m] (world)")
        top.set_ylabel("y [m]")
        top.set_title(f"t = {t - t0:5.2f} s")
        mk = rec.markers_at(t)
        if mk is not None:
            for x, y, r in mk.keepout_margin:
                top.add_patch(Circle((x, y), r, color="tab:orange", alpha=0.12, lw=0))
            for x, y, r in mk.keepout:
                top.add_patch(Circle((x, y), r, fill=False, color="tab:red", lw=1.2))
            for pts in mk.predictions:
                if len(pts):
                    top.plot(pts[:, 0], pts[:, 1], ":", color="tab:red", lw=1)
            for pts in mk.plans:
                if len(pts):
                    top.plot(pts[:, 0], pts[:, 1], "-", color="tab:cyan", lw=2, alpha=0.8)
            for a, b in mk.rods:
                top.plot([a[0], b[0]], [a[1], b[1]], "-", color="0.25", lw=3)
        for k, name in enumerate(rec.tracks):
            ts, xs = rec.tracks[name]
            sel = (ts <= t) & (ts >= t - trail_s)
            p = rec.position(name, t)
            person = name not in rec.drones
            c = "tab:red" if person else colors[k % len(colors)]
            if sel.any():
                top.plot(xs[sel, 0], xs[sel, 1], "-", color=c, lw=1, alpha=0.6)
            top.plot(p[0], p[1], "s" if person else "o", color=c, ms=7 if person else 6)
            top.annotate(name, (p[0], p[1]), textcoords="offset points", xytext=(5, 5),
                         fontsize=7)
        if side_view:
            side = axes[1][0]
            side.clear()
            (slo, shi) = _limits(rec, axes=(0, 2), pad=0.3)
            side.set_xlim(lo[0], hi[0])
            side.set_ylim(0.0, max(2.2, shi[1]))
            side.set_xlabel("x [m]")
            side.set_ylabel("z [m]")
            for k, name in enumerate(rec.tracks):
                p = rec.position(name, t)
                if name in rec.drones:
                    side.plot(p[0], p[2], "o", color=colors[k % len(colors)], ms=5)
                else:
                    side.plot([p[0], p[0]], [0, 2 * p[2]], "-", color="tab:red", lw=4,
                              alpha=0.5)
        return []

    fig.text(0.01, 0.005, "o drone (trail, cyan: planned horizon)   s person: red circle "
             "keep-out, orange + planner margin, dotted: predicted path   grey: rod",
             fontsize=7, color="0.3")
    anim = FuncAnimation(fig, draw, frames=n, blit=False)
    playback_fps = max(1.0, speed / frame_dt) if frame_dt > 0 else fps
    anim.save(str(out), writer=PillowWriter(fps=playback_fps))
    plt.close(fig)
    return out


class _Parser(argparse.ArgumentParser):
    """Usage errors in one line (``potgame animate: error: ...``), exit 2."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def main(argv=None) -> int:
    """``potgame animate RECORDING.mcap -o flight.gif``; exit 0, 2 on bad input.

    Bad input (options, a missing or unreadable recording, a recording
    without poses, an output that cannot be written) is one line on stderr.
    """
    ap = _Parser(prog="potgame animate", description=(
        "Draw a recorded flight (rosbag2 MCAP with /<name>/pose, e.g. out/demo/demo.mcap "
        "from make demo) as a GIF: top view (x-y) of the drones with their trails and "
        "planned horizons, the rod, the people with their keep-out cylinders and predicted "
        "paths, and the sim time; --side adds a side view (x-z)."))
    ap.add_argument("recording", help="rosbag2 MCAP file, e.g. out/demo/demo.mcap")
    ap.add_argument("-o", "--output", required=True, help="GIF to write (replaced if it exists)")
    ap.add_argument("--fps", type=float, default=10.0,
                    help="frames per second of sim time (default 10)")
    ap.add_argument("--speed", type=float, default=1.0,
                    help="playback speed (default 1 = real time; 2 = twice as fast)")
    ap.add_argument("--side", action="store_true", help="add a side view (x-z)")
    args = ap.parse_args(argv)
    if not (args.fps > 0 and args.speed > 0):
        print("potgame animate: --fps and --speed must be positive", file=sys.stderr)
        return 2
    if not str(args.output).lower().endswith(".gif"):
        print(f"potgame animate: --output: expected a .gif file, got {args.output}",
              file=sys.stderr)
        return 2
    try:
        rec = load_recording(args.recording)
    except AnimationError as err:
        print(f"potgame animate: {err}", file=sys.stderr)
        return 2
    try:
        out = animate(rec, args.output, fps=args.fps, speed=args.speed, side_view=args.side)
    except OSError as err:
        print(f"potgame animate: --output: cannot write {args.output}: {err.strerror or err}",
              file=sys.stderr)
        return 2
    print(f"wrote {out} ({len(rec.drones)} drones, {len(rec.people)} people, "
          f"{len(rec.markers)} planner frames)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
