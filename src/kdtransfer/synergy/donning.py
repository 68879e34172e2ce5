"""Re-donning check: which circular electrode rotation of each armband explains a new session.

A Myo armband has 8 electrodes around the arm; put on again it may sit rotated by k electrodes,
so that its channel i now records what channel (i + k) mod 8 recorded in the demonstration.
The fitted synergies W then no longer match the data: F̂ fell to 2-42 % of its value in such a
session, while nothing else looked wrong.

Law: for the candidate rotations k = (k_1, ..., k_B) of the B armbands (8^B candidates, 64 for
two Myos), the new session's envelopes are put back into the demonstration's channel order,

    M_k[j] = M_new[π_k(j)],   π_k(j) = b·8 + (i − k_b) mod 8   for channel j = b·8 + i,

normalised by the demonstration's per-channel reference, and fitted on the fixed W by exact
NNLS; the score is the global VAF of that fit, 1 − ||M_k − W C||² / ||M_k||². The rotation with
the highest VAF is chosen. It is refused (:class:`DonningError`) when its VAF is below
``min_vaf`` (nothing fits: another subject, a wrong stream, broken electrodes), and reported as
ambiguous when the runner-up is within ``margin`` of it.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray
from threadpoolctl import threadpool_limits

from kdtransfer.exceptions import KdTransferError, ParameterError, ShapeError
from kdtransfer.synergy.nnls import FixedNNLS
from kdtransfer.synergy.vaf import vaf

ARMBAND_SIZE = 8  # electrodes of a Myo armband
MIN_VAF = 0.85  # below this no rotation is accepted
AMBIGUITY_MARGIN = 0.01  # runner-up within this VAF of the best: reported as ambiguous


class DonningError(KdTransferError, ValueError):
    """No electrode rotation makes the new session fit the fitted synergies."""


@dataclass(frozen=True)
class RotationReport:
    """Result of :func:`find_rotation`.

    Attributes:
        shifts: the chosen rotation k_b of each armband (electrodes; 0 = as fitted).
        order: (d,) channel order to apply to the new session, ``M_new[order]``.
        vaf: VAF of the new session on W with that order.
        vaf_unrotated: VAF with the channels as recorded (k = 0).
        runner_up: VAF of the second-best rotation.
        ambiguous: the runner-up is within ``AMBIGUITY_MARGIN`` of the best.
        scores: {shifts: VAF} of every candidate.
    """

    shifts: tuple[int, ...]
    order: NDArray[np.int64]
    vaf: float
    vaf_unrotated: float
    runner_up: float
    ambiguous: bool
    scores: dict[tuple[int, ...], float] = field(repr=False)

    @property
    def rotated(self) -> bool:
        return any(self.shifts)

    def summary(self) -> str:
        what = (
            "armband rotation " + ", ".join(f"{k:+d}" for k in self.shifts) + " electrodes"
            if self.rotated
            else "no armband rotation"
        )
        return (
            f"{what}: VAF {self.vaf:.3f} (as recorded {self.vaf_unrotated:.3f}, next best "
            f"{self.runner_up:.3f}{', ambiguous' if self.ambiguous else ''})"
        )


def rotation_order(shifts: tuple[int, ...], armband_size: int = ARMBAND_SIZE) -> NDArray[np.int64]:
    """Channel order π_k that undoes the rotations ``shifts`` (one per armband):
    ``M_new[π_k]`` is in the demonstration's order when armband b's channel i now records
    electrode (i + k_b) mod 8."""
    out = []
    for b, k in enumerate(shifts):
        i = np.arange(armband_size)
        out.append(b * armband_size + (i - int(k)) % armband_size)
    return np.concatenate(out).astype(np.int64)


def find_rotation(
    W: ArrayLike,
    envelopes: ArrayLike,
    scale: ArrayLike | None,
    *,
    armband_size: int = ARMBAND_SIZE,
    min_vaf: float = MIN_VAF,
    margin: float = AMBIGUITY_MARGIN,
) -> RotationReport:
    """The circular electrode rotation of each armband that best explains ``envelopes``.

    Args:
        W: fitted synergies (d, n), d a multiple of ``armband_size``.
        envelopes: the new session's envelopes (d, k) in raw envelope units, channels as
            recorded.
        scale: the demonstration's per-channel envelope reference (d,), in the
            demonstration's channel order (``KinodynamicTransfer.emg_scale_``), applied after
            reordering; None if the envelopes need no reference.
        armband_size: electrodes per armband (Myo: 8).
        min_vaf: the lowest VAF accepted; margin: VAF gap below which the choice is ambiguous.

    Raises:
        DonningError when the best rotation's VAF is below ``min_vaf``; ShapeError /
        ParameterError for bad arguments.
    """
    w = np.asarray(W, dtype=float)
    m = np.asarray(envelopes, dtype=float)
    d = w.shape[0]
    if m.ndim != 2 or m.shape[0] != d or m.shape[1] < 1:
        raise ShapeError(f"envelopes must be ({d}, k) like W's rows, got {m.shape}")
    if armband_size < 2 or d % armband_size:
        raise ParameterError(
            f"the {d} channels must be whole armbands of armband_size = {armband_size}"
        )
    if not 0.0 < min_vaf < 1.0:
        raise ParameterError(f"min_vaf must be in (0, 1), got {min_vaf}")
    ref = np.ones(d) if scale is None else np.asarray(scale, dtype=float).reshape(-1)
    if ref.shape != (d,) or np.any(ref <= 0) or not np.all(np.isfinite(ref)):
        raise ParameterError(f"scale must be ({d},) finite values > 0")
    solver = FixedNNLS(w)
    bands = d // armband_size
    scores: dict[tuple[int, ...], float] = {}
    with threadpool_limits(1):  # small products: BLAS threads only stall on a busy machine
        for shifts in itertools.product(range(armband_size), repeat=bands):
            mk = m[rotation_order(shifts, armband_size)] / ref[:, None]
            scores[shifts] = vaf(mk, w @ solver.solve_many(mk))
    ranked = sorted(scores.items(), key=lambda kv: -kv[1])
    (best, best_vaf), (_, second) = ranked[0], ranked[1]
    unrotated = scores[(0,) * bands]
    report = RotationReport(
        shifts=best,
        order=rotation_order(best, armband_size),
        vaf=float(best_vaf),
        vaf_unrotated=float(unrotated),
        runner_up=float(second),
        ambiguous=bool(best_vaf - second < margin),
        scores=scores,
    )
    if best_vaf < min_vaf:
        raise DonningError(
            f"no electrode rotation fits the fitted synergies: best VAF {best_vaf:.3f} "
            f"(rotation {best}) < min_vaf = {min_vaf}; as recorded {unrotated:.3f}. Check the "
            "stream, the subject and the electrodes, or re-fit on a new demonstration"
        )
    return report
