"""Small assembly rules of the tick kernel's graph: summing task terms, intersecting bounds."""

from __future__ import annotations

import casadi as ca


def intersect(bounds: list[tuple[ca.SX, ca.SX]]) -> tuple[ca.SX, ca.SX]:
    """Element-wise intersection of a block's bounds (one bound: itself); ub wins on lb > ub."""
    lo, hi = bounds[0]
    if len(bounds) == 1:
        return lo, hi
    for lo_k, hi_k in bounds[1:]:
        lo, hi = ca.fmax(lo, lo_k), ca.fmin(hi, hi_k)
    return ca.fmin(lo, hi), hi


def total(terms: list) -> ca.SX:
    """Σ terms (0 for none; the one term itself for one, so a single task is unchanged)."""
    if not terms:
        return ca.SX(0.0)
    total = terms[0]
    for t in terms[1:]:
        total = total + t
    return total
