"""Where the package's installed files are (``share/potgame``), with a source fallback.

Also the ONE default scenario (:data:`DEFAULT_SCENARIO`): both nodes and the
demo runner fall back to it when no ``scenario`` is given.
"""
from __future__ import annotations

from pathlib import Path

PACKAGE = "potgame"
DEFAULT_SCENARIO = "rod_two_humans.yaml"
SOURCE_ROOT = Path(__file__).resolve().parents[3]
"""The repository root when running from a checkout (``src/potgame_shared/ros/..``)."""


def share_dir() -> Path | None:
    """``<prefix>/share/potgame`` from the ament index, or ``None`` if not installed."""
    try:
        from ament_index_python.packages import (PackageNotFoundError,
                                                 get_package_share_directory)
    except ImportError:
        return None
    try:
        return Path(get_package_share_directory(PACKAGE))
    except (PackageNotFoundError, OSError, ValueError):
        return None


def config_path(relative: str) -> Path:
    """``share/potgame/config/<relative>`` if installed, else ``<checkout>/config/<relative>``."""
    share = share_dir()
    if share is not None and (share / "config" / relative).is_file():
        return share / "config" / relative
    return SOURCE_ROOT / "config" / relative


def default_scenario_path(config_dir: Path | None = None) -> Path:
    """The default scenario ``<config>/scenarios/rod_two_humans.yaml``.

    Parameters
    ----------
    config_dir : Path, optional
        A ``config`` directory to take it from (the demo's chosen install or
        checkout); default: installed, else the checkout (:func:`config_path`).
    """
    if config_dir is not None:
        return Path(config_dir) / "scenarios" / DEFAULT_SCENARIO
    return config_path(f"scenarios/{DEFAULT_SCENARIO}")
