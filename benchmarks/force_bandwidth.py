"""Closed-loop force bandwidth of the hybrid controller in MuJoCo: gain and phase lag of the true
contact force against a sinusoidal force reference, per frequency.

Each row is ``kd.sim.simulate(kd.sim.Scenario.sine_force(mean, amplitude, f, ...), controller)``
with the hybrid controller at 1 kHz (``--rate`` for another rate) and
``PhaseSettings(draw_force_rate=--draw-force-rate)`` (the DRAW phase's force pre-filter).
The reference and MuJoCo's true normal force are fitted,
by least squares over whole periods of the DRAW phase after ``SKIP_S`` (the onset), with
c + a sin(2πft) + b cos(2πft); gain = |F₁| / |R₁| in dB (20 log₁₀), phase lag = arg R₁ − arg F₁
in degrees (+ = the force lags). The line is short (``SPEED`` m/s mean) so the path stays slow.

    python -m benchmarks.force_bandwidth                          # 0.5 … 10 Hz, the default
    python -m benchmarks.force_bandwidth --draw-force-rate 20     # compare another DRAW rate
    python -m benchmarks.force_bandwidth --quick               # one frequency (smoke test)

No wall-clock quantity is printed; the numbers are deterministic for a seed.
"""

from __future__ import annotations

import argparse
import math
import warnings

import numpy as np

import kdtransfer as kd
from kdtransfer.control import ContactPhase
from kdtransfer.control.shared.phases import PhaseSettings

FREQUENCIES = (0.5, 1.0, 2.0, 3.0, 5.0, 7.0, 10.0)
MEAN_N, AMPLITUDE_N = 6.0, 2.0
PERIODS = 4  # fitted periods per frequency (at least MIN_FIT_S of them)
MIN_FIT_S = 1.0
SKIP_S = 0.3  # s of DRAW skipped after the onset
SPEED = 0.01  # m/s, mean pen speed along the line


def fit_sine(t: np.ndarray, y: np.ndarray, f: float) -> complex:
    """Least-squares c + a sin(ωt) + b cos(ωt); returns the phasor a + i b (amplitude, phase)."""
    w = 2 * np.pi * f
    A = np.column_stack([np.ones_like(t), np.sin(w * t), np.cos(w * t)])
    _, a, b = np.linalg.lstsq(A, y, rcond=None)[0]
    return complex(a, b)


def response(
    f: float, draw_force_rate: float, rate: float, seed: int = 0
) -> tuple[float, float, int]:
    """(gain dB, phase lag deg, contact losses) of the closed loop at ``f`` Hz."""
    fit_s = max(PERIODS / f, MIN_FIT_S)
    fit_s = math.ceil(fit_s * f) / f  # whole periods
    duration = SKIP_S + fit_s + 0.2
    scn = kd.sim.Scenario.sine_force(
        mean=MEAN_N,
        amplitude=AMPLITUDE_N,
        frequency=f,
        duration=duration,
        length=SPEED * duration,
        controller_rate=rate,
        name=f"sine {f:g} Hz",
    )
    robot = kd.sim.default_robot()
    ctrl = kd.control.HybridForcePositionController(
        robot, dt=1.0 / rate, phases=PhaseSettings(draw_force_rate=draw_force_rate)
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = kd.sim.simulate(scn, controller=ctrl, seed=seed, raise_on_warning=False)
    s = res.t - res.stroke_start
    win = (s >= SKIP_S) & (s < SKIP_S + fit_s) & res.phase_mask(ContactPhase.DRAW)
    if win.sum() < 0.9 * fit_s / res.dt:
        return math.nan, math.nan, int(res.metrics["contact_losses"])
    ref = fit_sine(s[win], res.setpoint_force[win], f)
    out = fit_sine(s[win], res.contact_force[win], f)
    gain = 20 * math.log10(abs(out) / abs(ref))
    lag = math.degrees(np.angle(ref) - np.angle(out))
    lag = (lag + 180.0) % 360.0 - 180.0
    return gain, lag, int(res.metrics["contact_losses"])


def main(argv: list[str] | None = None) -> str:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--draw-force-rate", type=float, default=PhaseSettings().draw_force_rate)
    parser.add_argument("--rate", type=float, default=1000.0, help="controller rate, Hz")
    parser.add_argument("--quick", action="store_true", help="one frequency (2 Hz)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    freqs = (2.0,) if args.quick else FREQUENCIES
    header = (
        f"force {MEAN_N:g} ± {AMPLITUDE_N:g} N sine, draw_force_rate {args.draw_force_rate:g} N/s, "
        f"{args.rate:g} Hz controller\n\n"
        "| frequency (Hz) | gain (dB) | phase lag (°) | contact losses |\n|---|---|---|---|"
    )
    lines = [header]
    print(header, flush=True)
    for f in freqs:
        gain, lag, losses = response(f, args.draw_force_rate, args.rate, args.seed)
        lines.append(f"| {f:g} | {gain:+.2f} | {lag:.1f} | {losses} |")
        print(lines[-1], flush=True)
    return "\n".join(lines)


if __name__ == "__main__":
    main()
