"""Locating the Kinova Gen2 j2s6s200 URDF shipped in the ``example-robot-data`` wheel.

``example-robot-data`` 6.0 installs its robots under
``site-packages/cmeel.prefix/share/example-robot-data/robots/`` but ``import example_robot_data``
does not work, so the files are found on disk. Upstream: kinova-ros ``kinova_description``
(BSD licence).
"""

from __future__ import annotations

import site
import sys
import sysconfig
from functools import cache
from pathlib import Path

from kdtransfer.exceptions import KdTransferError

ROBOTS_SUBDIR = Path("cmeel.prefix") / "share" / "example-robot-data" / "robots"


def _site_dirs() -> list[Path]:
    dirs: list[str] = []
    for key in ("purelib", "platlib"):
        dirs.append(sysconfig.get_paths()[key])
    try:
        dirs.extend(site.getsitepackages())
    except AttributeError:  # pragma: no cover - virtualenv without getsitepackages
        pass
    dirs.extend(p for p in sys.path if p.endswith("site-packages"))
    seen: list[Path] = []
    for d in dirs:
        p = Path(d)
        if p not in seen:
            seen.append(p)
    return seen


@cache
def robots_dir() -> Path:
    """Folder holding example-robot-data's ``*_description`` folders."""
    for d in _site_dirs():
        cand = d / ROBOTS_SUBDIR
        if cand.is_dir():
            return cand
    raise KdTransferError(
        "example-robot-data robots not found; install the 'example-robot-data' package "
        f"(searched {', '.join(str(d / ROBOTS_SUBDIR) for d in _site_dirs())})"
    )


def robots_share_dir() -> Path:
    """The ``share`` folder that example-robot-data's ``package://example-robot-data/...`` mesh
    paths are relative to."""
    return robots_dir().parents[1]


def robot_file(description: str, relative: str) -> Path:
    """Path of ``relative`` inside ``<description>`` of example-robot-data, checked to exist."""
    path = robots_dir() / description / relative
    if not path.is_file():
        raise KdTransferError(f"{path} not found in example-robot-data")
    return path


def kinova_urdf_path() -> Path:
    """The Kinova Gen2 j2s6s200 URDF (kinova-ros, BSD)."""
    return robot_file("kinova_description", "robots/kinova.urdf")
