"""Plots of solved games (matplotlib, headless ``Agg`` backend)."""
from __future__ import annotations

from pathlib import Path
from typing import Mapping

import numpy as np

from .constraints import CylinderClearance, FixedDistance, MinDistance
from .game import Game


def pyplot():
    """``matplotlib.pyplot`` on the headless ``Agg`` backend (imported lazily)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def save_figure(fig, path, dpi=None) -> Path:
    """Lay out, write ``fig`` to ``path`` (parent folders created), close it.

    ``dpi``: resolution (dots per inch); ``None`` = matplotlib's default.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    pyplot().close(fig)
    return path


def plot_paths(game: Game, states: Mapping[str, np.ndarray], path, title: str = "",
               snapshots: int = 5) -> Path:
    """Draw every agent's planar path with start/goal markers and snapshots.

    At ``snapshots`` evenly spaced steps each agent is drawn as a disc of
    radius ``d/2`` for its tightest min-distance constraint (discs of two
    agents touch exactly when they are ``d`` apart, as in the paper's Fig. 3),
    rods as segments, and keep-out cylinders as circles around their agents.

    Parameters
    ----------
    states : mapping name -> ndarray (T+1, n_i)
    path : str or Path
        Output PNG.
    """
    plt = pyplot()
    from matplotlib.patches import Circle

    fig, ax = plt.subplots(figsize=(6.5, 6.0), dpi=120)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    radius = {}
    for c in game.constraints:
        if isinstance(c, MinDistance):
            for n in c.agents:
                radius[n] = min(radius.get(n, np.inf), c.min_distance / 2)
    keepout = {}
    for c in game.constraints:
        if isinstance(c, CylinderClearance):
            keepout[c.around] = max(keepout.get(c.around, 0.0), c.radius)
    T = game.horizon
    ks = np.unique(np.linspace(0, T, max(2, snapshots)).round().astype(int))
    for i, a in enumerate(game.agents):
        X = np.asarray(states[a.name])
        pos = list(a.dynamics.position_indices[:2])
        col = colors[i % len(colors)]
        ax.plot(X[:, pos[0]], X[:, pos[1]], "-", color=col, lw=1.5, label=a.name)
        ax.plot(X[0, pos[0]], X[0, pos[1]], "o", color=col, ms=7)
        ax.plot(X[-1, pos[0]], X[-1, pos[1]], "*", color=col, ms=12, mec="k", mew=0.5)
        for j, k in enumerate(ks):
            alpha = 0.15 + 0.6 * j / max(1, len(ks) - 1)
            if a.name in radius:
                ax.add_patch(Circle((X[k, pos[0]], X[k, pos[1]]), radius[a.name],
                                    color=col, alpha=alpha * 0.6, lw=0))
            if a.name in keepout:
                ax.add_patch(Circle((X[k, pos[0]], X[k, pos[1]]), keepout[a.name],
                                    fill=False, ls="--", color=col, alpha=alpha))
    for c in game.constraints:
        if isinstance(c, FixedDistance):
            A, B = np.asarray(states[c.a]), np.asarray(states[c.b])
            for k in ks:
                ax.plot([A[k, c.dims[0]], B[k, c.dims[0]]], [A[k, c.dims[1]], B[k, c.dims[1]]],
                        "-", color="0.25", lw=2.5, alpha=0.8)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, alpha=0.3)
    ax.set_title(title or "potential-game solution (o start, * end)")
    ax.legend(loc="best", fontsize=8)
    return save_figure(fig, path)
