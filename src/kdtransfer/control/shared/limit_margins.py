"""Margins from the arm's and the contact's limits that both controllers keep.

* ``POSITION_MARGIN_RAD``: every joint position range [q⁻, q⁺] of the limits table
  (:mod:`kdtransfer.robot.limits`) is used shrunk by this much at each end — by the hybrid
  controller's joint-acceleration bounds and by the admittance controller's mink
  ``ConfigurationLimit`` (kdtransfer choice: about 1° of room for the motion within one tick
  and for the servo's overshoot).
* The force cap f_cap, the most normal force a controller will ever ask for, N: in
  [``MIN_FORCE_CAP_N``, ``MAX_FORCE_CAP_N``] (kdtransfer choice: the drawing forces of the
  paper are below 15 N; 50 N stays far inside what the pen mount and the mat stand).
"""

from __future__ import annotations

from kdtransfer.control.contracts.parameters import check_gain

POSITION_MARGIN_RAD = 0.02
MIN_FORCE_CAP_N = 0.1
MAX_FORCE_CAP_N = 50.0


def check_force_cap(value: float) -> float:
    """``value`` as a float if it is a finite force cap in [MIN_FORCE_CAP_N, MAX_FORCE_CAP_N]
    (N); raises :class:`~kdtransfer.exceptions.ParameterError` naming ``force_cap``."""
    return check_gain("force_cap", value, MIN_FORCE_CAP_N, MAX_FORCE_CAP_N)
