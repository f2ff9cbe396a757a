"""Plots of a campaign (matplotlib, Agg): clearance histogram, outcomes per
family, solve-time CDF, and the top-view paths of single episodes."""
from __future__ import annotations

from pathlib import Path
from typing import List

import numpy as np

from potgame_planner.plotting import pyplot, save_figure

from .stats import rates

plt = pyplot()          # headless Agg backend
_DPI = 110


def clearance_histogram(records: List[dict], path: Path) -> None:
    """Histogram of each episode's smallest clearance margin (m; < 0 = inside)."""
    m = [r["min_clearance_margin_m"] for r in records if r["min_clearance_margin_m"] is not None]
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.hist(m, bins=30, color="tab:blue")
    ax.axvline(0.0, color="tab:red", lw=1, label="keep-out radius")
    ax.set_xlabel("min clearance margin (m): horizontal distance - keep-out radius")
    ax.set_ylabel("episodes")
    ax.legend()
    save_figure(fig, path, dpi=_DPI)


def outcomes_per_family(records: List[dict], path: Path) -> None:
    """Bars: arrived / collision / timeout rate per family, with Wilson intervals."""
    fams = sorted({r["family"] for r in records})
    kinds = ("arrived", "collision", "timeout")
    fig, ax = plt.subplots(figsize=(max(6, 1.2 * len(fams) + 2), 3.8))
    width = 0.8 / len(kinds)
    for j, kind in enumerate(kinds):
        vals, lo, hi = [], [], []
        for f in fams:
            r = rates([x for x in records if x["family"] == f])[kind]
            vals.append(r["rate"])
            lo.append(r["rate"] - r["wilson95"][0])
            hi.append(r["wilson95"][1] - r["rate"])
        x = np.arange(len(fams)) + (j - 1) * width
        ax.bar(x, vals, width, yerr=[lo, hi], capsize=3, label=kind)
    ax.set_xticks(np.arange(len(fams)))
    ax.set_xticklabels(fams, rotation=20)
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("rate (Wilson 95 %)")
    ax.legend()
    save_figure(fig, path, dpi=_DPI)


def solve_time_cdf(solve_times_s: List[float], path: Path) -> None:
    """Empirical CDF of the solves' wall times (s, log axis)."""
    v = np.sort(np.asarray(solve_times_s, float))
    fig, ax = plt.subplots(figsize=(6, 3.5))
    if v.size:
        ax.step(np.maximum(v, 1e-5), np.arange(1, v.size + 1) / v.size, where="post")
        ax.set_xscale("log")
    ax.axvline(0.1, color="tab:red", lw=1, label="period 0.1 s")
    ax.set_xlabel("solve wall time (s)")
    ax.set_ylabel("fraction of solves")
    ax.legend()
    save_figure(fig, path, dpi=_DPI)


def episode_paths(track: dict, record: dict, path: Path) -> None:
    """Top view of one episode: drone and person paths, keep-outs at closest approach."""
    fig, ax = plt.subplots(figsize=(6, 5))
    t = np.asarray(track["t"])
    for n, xyz in track["drones"].items():
        xyz = np.asarray(xyz)
        ax.plot(xyz[:, 0], xyz[:, 1], "-", lw=1.5, label=n)
        ax.plot(xyz[0, 0], xyz[0, 1], "o", color="k", ms=3)
    for n, xy in track["people"].items():
        xy = np.asarray(xy)
        ax.plot(xy[:, 0], xy[:, 1], "--", lw=1, label=n)
        if len(t) and track["drones"]:
            d = np.min([np.hypot(*(np.asarray(v)[:, :2] - xy).T)
                        for v in track["drones"].values()], axis=0)
            k = int(np.argmin(d))
            r = float(track["radius"].get(n, 0.632))
            ax.add_patch(plt.Circle(xy[k], r, color="tab:red", alpha=0.2))
    ax.set_aspect("equal", adjustable="datalim")
    ax.margins(0.15)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    margin = record.get("min_clearance_margin_m")
    ax.set_title(f"episode {record['index']} ({record['family']}): arrived {record['arrived']}, "
                 f"collision {record['collision']}\nmin margin "
                 f"{'n/a' if margin is None else f'{margin:.3f} m'}, end {record['end']}",
                 fontsize=9)
    ax.legend(fontsize=7, loc="best")
    save_figure(fig, path, dpi=_DPI)


def save_track(track: dict, path: Path) -> None:
    """Store a track as ``.npz`` (``t``, ``drone_<n>``, ``person_<n>``, ``radius_<n>``)."""
    arrays = {"t": np.asarray(track["t"])}
    arrays.update({f"drone_{n}": np.asarray(v) for n, v in track["drones"].items()})
    arrays.update({f"person_{n}": np.asarray(v) for n, v in track["people"].items()})
    arrays.update({f"radius_{n}": np.asarray(r) for n, r in track["radius"].items()})
    np.savez_compressed(path, **arrays)


def load_track(path: Path) -> dict:
    """Inverse of :func:`save_track`."""
    with np.load(path) as z:
        out = {"t": z["t"], "drones": {}, "people": {}, "radius": {}}
        for k in z.files:
            for prefix, key in (("drone_", "drones"), ("person_", "people"),
                                ("radius_", "radius")):
                if k.startswith(prefix):
                    v = z[k]
                    out[key][k[len(prefix):]] = float(v) if key == "radius" else v
    return out
