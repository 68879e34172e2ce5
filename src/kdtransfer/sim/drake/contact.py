"""The pen/surface contact model of the Drake engine and its parameters.

Drake's discrete ``MultibodyPlant`` (1 ms step) offers two ways to turn geometry overlap into a
contact force (Drake's "Contact Modeling" documentation):

* **point contact** (``model="point"``): one contact point per overlapping pair, normal force
  ``f_n = k·x`` for penetration x (m), with ``k`` the *combined* stiffness of the two
  geometries in series, ``k = k_a k_b / (k_a + k_b)``. We give both geometries ``2·stiffness``,
  so ``k = stiffness`` (N/m) and the static sink under a load F is ``F / stiffness``
  (6 N on 6e3 N/m: 1 mm).
* **hydroelastic contact** (``model="hydroelastic"``): the pen tip is a *compliant*
  hydroelastic sphere, the surface a *rigid* box; the force is the integral of a pressure field
  over the contact patch, the pressure rising linearly from 0 at the tip's surface to
  ``hydroelastic_modulus`` E (Pa) at its centre (for the 2 mm tip: p = E·depth / r). The patch
  is a polygon mesh; the simulated mat shares the patch's force among its faces in proportion
  to pressure × area (``DrakeEngine``).

Dissipation depends on the discrete solver (``approximation``):

* ``"sap"`` (default): Drake's SAP solver models the normal force as a linear Kelvin–Voigt
  element, ``f_n = k (x − τ_r·v_n)`` while in contact (v_n the separation speed, m/s), i.e. a
  damping ``c = τ_r·k`` with the **relaxation time** τ_r (s, ``relaxation_time``, Drake's
  ``relaxation_time`` proximity property). SAP ignores the Hunt–Crossley ``dissipation``. A
  long τ_r makes the contact a damper: Drake's 0.1 s default gives c = 600 N·s/m at
  6e3 N/m, and the pen bounces on the nominal stroke (``docs/contact_models.md``). 5 ms gives
  c = 30 N·s/m, a lightly damped spring for the tip's effective mass m ≈ 2.8 kg
  (ζ = τ_r·√(k/m)/2 ≈ 0.12 at 6e3 N/m): the force loop sees a spring, as on a real
  compliant surface;
* ``"lagged"`` / ``"similar"`` / ``"tamsi"``: Hunt–Crossley ``f_n = k x (1 − d·v_n)``
  with ``dissipation`` d (s/m); the relaxation time is not used.

Friction: Coulomb, static = dynamic = the scenario's μ on both geometries (Drake combines two
coefficients as 2μ_aμ_b/(μ_a + μ_b), = μ for equal ones), regularised by the discrete solver
(SAP: its own near-rigid regularisation; the others: Drake's stiction tolerance).

The defaults were chosen by measurement (``benchmarks/engines.py --sweep``; the numbers and
what each parameter does to them are in ``docs/contact_models.md``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from kdtransfer.exceptions import ParameterError

CONTACT_MODELS = ("point", "hydroelastic")
PEN_TIP_RADIUS = 0.002  # m, the MJCF's pen_tip sphere
MAX_HYDRO_SINK_FRACTION = 0.5  # of the tip radius, for DrakeContact.for_sink
APPROXIMATIONS = ("sap", "lagged", "similar", "tamsi")


@dataclass(frozen=True)
class DrakeContact:
    """Contact model and parameters of the Drake engine (see the module docstring).

    Attributes:
        model: ``"point"`` or ``"hydroelastic"``.
        approximation: Drake's discrete contact approximation, ``"sap"`` (default),
            ``"lagged"``, ``"similar"`` or ``"tamsi"``.
        stiffness: point contact: combined normal stiffness, N/m (sink = load / stiffness);
            also the links' contact with the surface and table in both models.
        relaxation_time: SAP's relaxation time τ_r, s (damping c = τ_r·k).
        dissipation: Hunt–Crossley dissipation d, s/m (non-SAP approximations only).
        hydroelastic_modulus: hydroelastic modulus E of the compliant pen tip, Pa.
        resolution_hint: hydroelastic tip mesh resolution (edge length), m.
    """

    model: str = "point"
    approximation: str = "sap"
    stiffness: float = 6.0e3
    relaxation_time: float = 0.005
    dissipation: float = 5.0
    hydroelastic_modulus: float = 4.0e6
    resolution_hint: float = 0.0005

    def __post_init__(self) -> None:
        if self.model not in CONTACT_MODELS:
            raise ParameterError(
                f"DrakeContact.model must be one of {CONTACT_MODELS}, got {self.model!r}"
            )
        if self.approximation not in APPROXIMATIONS:
            raise ParameterError(
                f"DrakeContact.approximation must be one of {APPROXIMATIONS}, got "
                f"{self.approximation!r}"
            )
        checks = (
            ("stiffness", self.stiffness, 10.0, 1e8),
            ("relaxation_time", self.relaxation_time, 0.0, 1.0),
            ("dissipation", self.dissipation, 0.0, 1e3),
            ("hydroelastic_modulus", self.hydroelastic_modulus, 1e3, 1e12),
            ("resolution_hint", self.resolution_hint, 1e-5, 0.01),
        )
        for name, val, lo, hi in checks:
            if not (isinstance(val, (int, float)) and math.isfinite(val) and lo <= val <= hi):
                raise ParameterError(f"DrakeContact.{name} must be in [{lo}, {hi}], got {val!r}")

    @classmethod
    def for_sink(
        cls, sink: float, load: float = 6.0, model: str = "point", **fields: object
    ) -> DrakeContact:
        """The contact whose static sink under ``load`` N is ``sink`` m.

        Point: k = load / sink. Hydroelastic (a compliant sphere of radius r on a rigid plane,
        pressure E·(depth below the sphere's surface)/r): the force at penetration δ is
        F = ∫₀^a 2πρ·E(δ − ρ²/2r)/r dρ with a² = 2rδ, i.e. F = πEδ², so E = load / (π sink²);
        the sink must stay below ``MAX_HYDRO_SINK_FRACTION`` of the tip radius (deeper, the tip
        would sink through its own pressure-field mesh).
        """
        if not (math.isfinite(sink) and sink > 0.0 and math.isfinite(load) and load > 0.0):
            raise ParameterError(f"for_sink needs sink > 0 m and load > 0 N, got {sink}, {load}")
        if model == "hydroelastic":
            most = MAX_HYDRO_SINK_FRACTION * PEN_TIP_RADIUS
            if sink > most:
                raise ParameterError(
                    f"for_sink: a hydroelastic sink of {sink} m is deeper than {most} m "
                    f"({MAX_HYDRO_SINK_FRACTION} × the {PEN_TIP_RADIUS} m tip radius)"
                )
            e = load / (math.pi * sink**2)
            return cls(model=model, hydroelastic_modulus=e, **fields)  # type: ignore[arg-type]
        return cls(model=model, stiffness=load / sink, **fields)  # type: ignore[arg-type]
