"""Locating the files shipped with cowalk: robot models, hydra configs, scenarios.

In a wheel they live inside the package, under ``sim/_data/{models,configs,scenarios}`` (pyproject's
force-include); in the source tree (editable install) they are the repository's top-level folders.
"""

from __future__ import annotations

from pathlib import Path

import sim

from .errors import unknown_name

_PACKAGE_DATA = Path(sim.__file__).resolve().parent / "_data"
_REPO_ROOT = Path(sim.__file__).resolve().parent.parent


def _folder(name: str) -> Path:
    """The shipped folder ``name``: package data first, then the repository root."""
    for root in (_PACKAGE_DATA, _REPO_ROOT):
        candidate = root / name
        if candidate.is_dir():
            return candidate
    raise FileNotFoundError(f"cowalk data folder {name!r} not found under {_PACKAGE_DATA} or {_REPO_ROOT}")


def models_dir() -> Path:
    """Folder with one sub-folder per robot model."""
    return _folder("models")


def configs_dir() -> Path:
    """Folder with the hydra configuration tree."""
    return _folder("configs")


def scenarios_dir() -> Path:
    """Folder with the scenario YAML files."""
    return _folder("scenarios")


def available_robots() -> list[str]:
    """Names of the robots shipped (folders under models/ that hold a scene.xml), sorted."""
    return sorted(p.name for p in models_dir().iterdir() if (p / "scene.xml").is_file())


def _robot_dir(robot: str) -> Path:
    robots = available_robots()
    if robot not in robots:
        raise unknown_name("robot", robot, robots)
    return models_dir() / robot


def scene_path(robot: str = "hrp4like") -> Path:
    """Path of the robot's MuJoCo scene (robot + floor + keyframes).

    Raises:
        SimError: unknown robot; the message lists the available ones.
    """
    return _robot_dir(robot) / "scene.xml"


def robot_path(robot: str = "hrp4like") -> Path:
    """Path of the robot-only MJCF ``models/<robot>/<robot>.xml`` (what Pinocchio loads).

    Raises:
        SimError: unknown robot; the message lists the available ones.
    """
    return _robot_dir(robot) / f"{robot}.xml"
