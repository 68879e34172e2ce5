"""The force-sensor tare: a bias b estimated from free-space readings, subtracted from later ones.

Both controllers tare the normal-force reading the same way; each decides *when* a reading is
a free-space one (the hybrid controller: in APPROACH above
:data:`~kdtransfer.control.shared.tick_monitor.TARE_HEIGHT_M`; the admittance controller: in
its approach stage above that height, before the stroke's first contact). Each accepted
reading f updates the mean m of the n readings accepted so far::

    T = ∞:  m ← m + (f − m) / n                      (the running mean)
    T < ∞:  m ← m + max(dt / T, 1 / n) · (f − m)     (the running mean, then an exponential
                                                      average of time constant T, s)

then m is limited to ±``max_bias`` (N), and b = m once |m| > ``deadband`` (N), else b = 0 (a
smaller free-space reading is the pen's inertia and sensor noise, which subtracting would only
turn into a constant offset of the force loop). A reading is accepted when it lies within
±``window`` (N) of m (``centred=True``) or of zero (``centred=False``); a larger one is not a
bias but a contact or a fault (an *outlier*). b is kept until :meth:`ForceTare.reset`.
"""

from __future__ import annotations

import math

from kdtransfer.control.contracts.parameters import check_gain
from kdtransfer.exceptions import ParameterError


class ForceTare:
    """The tare of the module docstring.

    Args:
        dt: control period, s.
        time_constant: T, s (``math.inf``: the plain running mean).
        max_bias: the largest |b|, N.
        deadband: |m| at or below which b = 0, N.
        window: half-width of the acceptance window, N.
        centred: the window is centred on m (True) or on zero (False).
    """

    def __init__(
        self,
        dt: float,
        time_constant: float,
        max_bias: float,
        deadband: float,
        window: float,
        centred: bool,
    ) -> None:
        self.dt = check_gain("dt", dt, 1e-6, 1.0)
        if not (isinstance(time_constant, int | float) and time_constant > 0.0):
            raise ParameterError(
                f"ForceTare.time_constant must be > 0 s (math.inf allowed), got {time_constant!r}"
            )
        self.time_constant = float(time_constant)
        self.max_bias = check_gain("max_bias", max_bias, 0.0, 100.0)
        self.deadband = check_gain("deadband", deadband, 0.0, 100.0)
        self.window = check_gain("window", window, 0.0, 100.0)
        self.centred = bool(centred)
        self._running = math.isinf(self.time_constant)
        self._gain = 0.0 if self._running else min(1.0, self.dt / self.time_constant)
        self.reset()

    def reset(self) -> None:
        """No bias, no readings."""
        self.bias = 0.0  # N, b
        self.mean = 0.0  # N, m
        self.n = 0

    def sample(self, f: float) -> bool:
        """Add one free-space reading f (N); returns whether it was accepted (False: an
        outlier, which leaves b unchanged)."""
        m = self.mean
        if not abs(f - m if self.centred else f) <= self.window:  # NaN: not accepted
            return False
        self.n = n = self.n + 1
        if self._running:
            m = m + (f - m) / n
        else:
            m = m + max(self._gain, 1.0 / n) * (f - m)
        limit = self.max_bias
        self.mean = m = min(limit, max(-limit, m))
        self.bias = m if abs(m) > self.deadband else 0.0
        return True
