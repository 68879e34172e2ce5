"""Contact chatter: repeated short losses of contact that a loss timeout does not see.

A controller declares contact lost only after the force has stayed below its threshold for a
loss time (15 ms by default, ``PhaseSettings``); a pen that bounces — gaps of a few ms, many
times — stays "in contact" for it and its status stays OK. This module counts those gaps in a
trial's true contact force, so that a table or a test can report chatter:

* a *gap* is a run of ticks with F <= ``CONTACT_EPS_N`` (``sim/metrics.py``) that starts after a
  tick in contact, inside the mask (the stroke while a positive force is wanted);
* ``contact_chatter`` = the number of gaps shorter than ``CHATTER_GAP_MAX_S`` (15 ms: shorter
  than the controller's loss time, so invisible to it), whatever their length otherwise (one
  tick counts);
* ``chatter`` = 1.0 when ``contact_chatter >= CHATTER_MIN_GAPS`` (3: a single gap can be a
  bump; three are a pattern), else 0.0 — the documented flag of a run with chatter.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

CHATTER_GAP_MAX_S = 0.015  # s, the controller's default contact-loss time
CHATTER_MIN_GAPS = 3  # short gaps from which a run is flagged as chattering


def contact_gaps(in_contact: NDArray[np.bool_], mask: NDArray[np.bool_]) -> NDArray[np.int64]:
    """Lengths (ticks) of every gap of contact that starts inside ``mask`` after a tick in
    contact; a gap ends at the next contact or where the mask ends."""
    c = np.asarray(in_contact, dtype=bool)
    m = np.asarray(mask, dtype=bool)
    n = c.shape[0]
    if n < 2:
        return np.zeros(0, dtype=np.int64)
    starts = np.flatnonzero(m[1:] & m[:-1] & c[:-1] & ~c[1:]) + 1
    lengths = []
    for i in starts.tolist():
        j = i
        while j < n and m[j] and not c[j]:
            j += 1
        lengths.append(j - i)
    return np.asarray(lengths, dtype=np.int64)


def chatter_metrics(
    in_contact: NDArray[np.bool_], mask: NDArray[np.bool_], dt: float
) -> dict[str, float]:
    """``contact_chatter`` (short gaps, count) and ``chatter`` (flag) — see the module docstring."""
    gaps = contact_gaps(in_contact, mask)
    short = int((gaps * dt < CHATTER_GAP_MAX_S - 1e-12).sum())
    return {"contact_chatter": short, "chatter": float(short >= CHATTER_MIN_GAPS)}
