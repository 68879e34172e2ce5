"""Drawn test shapes in the surface frame: letters, a polyline and a spiral, with timestamps.

Each function returns ``(t, p)``: sample times (s) and points (k, 2) in the drawing plane's
x, y (m, centred near the origin), the input ``kd.tracking.retime(t, p)`` takes. They exercise
the retiming's cases: corners (M, Z and the polyline turn at their vertices, where the retimed
pen stops), a smooth curve without corner (S: two half circles joined with a common tangent)
and a long curve of slowly growing radius (the spiral).

* :func:`letter_m`: 5 vertices, 8 cm × 6 cm, one vertex per second.
* :func:`letter_z`: 4 vertices, 6 cm × 6 cm, one vertex every 0.5 s.
* :func:`polyline`: 5 vertices of an irregular open pentagon (7 cm × 6 cm), one per second.
* :func:`letter_s`: two half circles of radius 1.5 cm, ``2 n − 1`` points over 3 s.
* :func:`spiral`: r(θ) = 5 mm + 5 cm · θ / (6π) over three turns, ``n`` points over 10 s.

:data:`SHAPES` maps a short name to each shape's ``(t, p)``.
"""

from __future__ import annotations

import numpy as np

from kdtransfer.interface.arrays import FloatArray

Shape = tuple[FloatArray, FloatArray]


def letter_m() -> Shape:
    """The letter M: five vertices (m), one per second."""
    p = np.array([[-0.04, -0.03], [-0.04, 0.03], [0.0, 0.0], [0.04, 0.03], [0.04, -0.03]])
    return np.arange(5.0), p


def letter_z() -> Shape:
    """The letter Z: four vertices (m), one every 0.5 s."""
    p = np.array([[-0.03, 0.03], [0.03, 0.03], [-0.03, -0.03], [0.03, -0.03]])
    return 0.5 * np.arange(4.0), p


def polyline() -> Shape:
    """An irregular open polyline of five vertices (m), one per second."""
    p = np.array([[0.0, 0.0], [0.05, 0.01], [0.07, -0.03], [0.02, -0.05], [-0.03, -0.02]])
    return np.arange(5.0), p


def letter_s(n: int = 200) -> Shape:
    """The letter S: two half circles of 1.5 cm radius joined smoothly (no corner),
    ``2 n − 1`` points evenly spaced in time over 3 s."""
    a = np.linspace(0.0, 1.5 * np.pi, n)
    top = np.stack([0.015 * np.cos(a), 0.015 + 0.015 * np.sin(a)], 1)
    b = np.linspace(0.5 * np.pi, -np.pi, n)[1:]
    bottom = np.stack([0.015 * np.cos(b), -0.015 + 0.015 * np.sin(b)], 1)
    p = np.vstack([top, bottom])
    return np.linspace(0.0, 3.0, len(p)), p


def spiral(n: int = 400) -> Shape:
    """Three turns of r(θ) = 5 mm + 5 cm · θ / (6π), ``n`` points over 10 s."""
    th = np.linspace(0, 6 * np.pi, n)
    r = 0.005 + 0.05 * th / (6 * np.pi)
    return np.linspace(0.0, 10.0, n), np.stack([r * np.cos(th), r * np.sin(th)], 1)


SHAPES: dict[str, Shape] = {
    "M": letter_m(),
    "polyline": polyline(),
    "Z": letter_z(),
    "S": letter_s(),
    "spiral 10 s": spiral(),
}
