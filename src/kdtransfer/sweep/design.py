"""What a sweep runs: designs (grid, seeded random, explicit list) expanded into episodes.

An *episode* is one closed-loop ``simulate`` call: a :class:`~kdtransfer.sim.Scenario`, the
controller parameters of that point and a noise seed. Points of a design are dicts in one
namespace of *axis names*:

* a :class:`~kdtransfer.sim.Scenario` field with a scalar value (``friction``,
  ``surface_tilt_deg``, ``surface_offset``, ``tool_mass``, ``arm_mass_scale``,
  ``controller_rate``, ``start_height``, ``force_source`` ...);
* a line-stroke parameter, rebuilding the reference with ``Scenario.line_drawing``: ``force``
  (N), ``length`` (m), ``duration`` (s) or ``speed`` (mean speed L/T, m/s; duration = L/speed);
* ``ctrl.<name>``: a controller parameter handed to the controller factory
  (:func:`kdtransfer.sweep.episode.hybrid_factory` reads ``ctrl.force_cap``,
  ``ctrl.friction_coefficient``, ``ctrl.gains.<HybridGains field>``,
  ``ctrl.phases.<PhaseSettings field>`` and the other keyword arguments of
  ``HybridForcePositionController``).

Every point is run once per replicate r = 0 … repeats − 1 with noise seed ``seed + r``. The
episode id is the first 16 hex digits of the SHA-256 of a canonical JSON description (the
scenario's fields with a digest of its reference arrays, the controller parameters and the
seed), so the same sweep gives the same ids in any process, and a changed point a new one.
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from kdtransfer.exceptions import ParameterError
from kdtransfer.sim.scenario import Scenario

CTRL_PREFIX = "ctrl."
LINE_FIELDS = ("force", "length", "duration", "speed")
LINE_DEFAULTS = {"force": 8.0, "length": 0.12, "duration": 3.0}
_NOT_AXES = ("reference", "mat", "sensor")  # Scenario fields that are objects, not values
SCENARIO_FIELDS = tuple(f.name for f in dataclasses.fields(Scenario) if f.name not in _NOT_AXES)
DISTRIBUTIONS = ("uniform", "loguniform", "normal", "choice", "integers")


def check_axis(name: str) -> None:
    """Raise :class:`ParameterError` unless ``name`` is a known axis (see the module docstring)."""
    if not isinstance(name, str):
        raise ParameterError(f"sweep axis names must be strings, got {name!r}")
    if name in SCENARIO_FIELDS or name in LINE_FIELDS:
        return
    if name.startswith(CTRL_PREFIX) and len(name) > len(CTRL_PREFIX):
        return
    raise ParameterError(
        f"unknown sweep axis {name!r}: expected a Scenario field ({', '.join(SCENARIO_FIELDS)}), "
        f"a line parameter ({', '.join(LINE_FIELDS)}) or 'ctrl.<controller parameter>'"
    )


def _plain(value: Any) -> Any:
    """NumPy scalars → Python scalars; lists/tuples element-wise (JSON-able, exact floats)."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, (list, tuple)):
        return tuple(_plain(v) for v in value)
    return value


@dataclass(frozen=True)
class Episode:
    """One simulation of a sweep.

    Attributes:
        index: position in the design (0-based, replicates of a point are consecutive).
        episode_id: stable id (see the module docstring).
        scenario: what to simulate.
        params: controller parameters (``ctrl.`` stripped) for the factory.
        values: the point's axis values (columns of its row).
        seed: noise seed of ``simulate``.
    """

    index: int
    episode_id: str
    scenario: Scenario
    params: dict[str, Any]
    values: dict[str, Any]
    seed: int


def reference_digest(scenario: Scenario) -> str:
    """SHA-256 (16 hex digits) of the scenario's reference arrays (t, p, v, a, force)."""
    ref = scenario.resolved_reference()
    h = hashlib.sha256()
    for arr in (ref.t, ref.p, ref.v, ref.a, ref.force):
        a = np.ascontiguousarray(arr, dtype=float)
        h.update(str(a.shape).encode())
        h.update(a.tobytes())
    return h.hexdigest()[:16]


def scenario_values(scenario: Scenario) -> dict[str, Any]:
    """The scalar fields of a scenario (tuples kept; the objects left out)."""
    return {name: _plain(getattr(scenario, name)) for name in SCENARIO_FIELDS}


def episode_id(scenario: Scenario, params: Mapping[str, Any], seed: int) -> str:
    """The stable id of one episode (see the module docstring)."""
    desc = {
        "scenario": scenario_values(scenario),
        "reference": reference_digest(scenario),
        "mat": repr(scenario.mat),
        "sensor": repr(scenario.sensor),
        "controller": {k: _plain(v) for k, v in sorted(params.items())},
        "seed": int(seed),
    }
    text = json.dumps(desc, sort_keys=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def build_scenario(values: Mapping[str, Any], base: Scenario | None = None) -> Scenario:
    """The scenario of a point: ``base`` with its Scenario fields replaced, or a line stroke
    (``Scenario.line_drawing``) from the line parameters and fields when ``base`` is None."""
    fields = {k: v for k, v in values.items() if k in SCENARIO_FIELDS}
    line = {k: v for k, v in values.items() if k in LINE_FIELDS}
    if base is not None:
        if line:
            raise ParameterError(
                f"line parameters {sorted(line)} need a line stroke: give them in the design or "
                "in a mapping base, not with a Scenario base"
            )
        return base.replace(**fields)
    if "speed" in line:
        if "duration" in line:
            raise ParameterError("give either 'duration' or 'speed' for the line, not both")
        speed = float(line.pop("speed"))
        if not (math.isfinite(speed) and speed > 0):
            raise ParameterError(f"speed must be a positive number of m/s, got {speed!r}")
        line["duration"] = float(line.get("length", LINE_DEFAULTS["length"])) / speed
    kwargs = {**LINE_DEFAULTS, **line}
    return Scenario.line_drawing(**kwargs, **fields)


class Design:
    """Base class of designs: a list of points (axis name → value) or of scenarios."""

    def points(self) -> list[tuple[Scenario | None, dict[str, Any]]]:
        """(explicit scenario or None, axis values) per point."""
        raise NotImplementedError

    @property
    def axes(self) -> tuple[str, ...]:
        """The axis names that vary, in order."""
        raise NotImplementedError

    def describe(self) -> dict[str, Any]:
        """A JSON-able description (for a sweep folder's ``sweep.json``)."""
        return {"kind": type(self).__name__}


class Grid(Design):
    """The Cartesian product of ``axes`` (name → values); the last axis varies fastest."""

    def __init__(self, axes: Mapping[str, Sequence[Any]]) -> None:
        if not axes:
            raise ParameterError("a grid needs at least one axis")
        self._axes: dict[str, tuple[Any, ...]] = {}
        for name, values in axes.items():
            check_axis(name)
            vals = tuple(_plain(v) for v in np.atleast_1d(np.asarray(values, dtype=object)))
            if not vals:
                raise ParameterError(f"grid axis {name!r} has no values")
            self._axes[name] = vals

    @property
    def axes(self) -> tuple[str, ...]:
        return tuple(self._axes)

    @property
    def values(self) -> dict[str, tuple[Any, ...]]:
        return dict(self._axes)

    def points(self) -> list[tuple[Scenario | None, dict[str, Any]]]:
        names = list(self._axes)
        return [
            (None, dict(zip(names, combo, strict=True)))
            for combo in itertools.product(*self._axes.values())
        ]

    def describe(self) -> dict[str, Any]:
        return {"kind": "grid", "axes": {k: list(v) for k, v in self._axes.items()}}


def _draw(name: str, spec: Any, rng: np.random.Generator, n: int) -> list[Any]:
    """n draws of one field's distribution (see :class:`RandomDesign`)."""
    if hasattr(spec, "rvs"):  # a frozen scipy.stats distribution
        return [_plain(v) for v in np.atleast_1d(spec.rvs(size=n, random_state=rng))]
    if not (isinstance(spec, (tuple, list)) and spec and spec[0] in DISTRIBUTIONS):
        raise ParameterError(
            f"distribution of {name!r} must be a scipy.stats frozen distribution or a tuple "
            f"whose first item is one of {DISTRIBUTIONS}, got {spec!r}"
        )
    kind, args = spec[0], spec[1:]
    if kind == "choice":
        if len(args) != 1 or not len(args[0]):
            raise ParameterError(f"{name!r}: ('choice', [values ...]) expected, got {spec!r}")
        options = list(args[0])
        return [_plain(options[i]) for i in rng.integers(0, len(options), size=n)]
    if len(args) != 2 or not all(isinstance(a, (int, float)) for a in args):
        raise ParameterError(f"{name!r}: ({kind!r}, a, b) with two numbers expected, got {spec!r}")
    a, b = float(args[0]), float(args[1])
    if kind == "normal":
        return rng.normal(a, b, size=n).tolist()
    if not a < b:
        raise ParameterError(f"{name!r}: {kind} needs low < high, got {a}, {b}")
    if kind == "uniform":
        return rng.uniform(a, b, size=n).tolist()
    if kind == "integers":
        return rng.integers(int(a), int(b), size=n, endpoint=True).tolist()
    if a <= 0:
        raise ParameterError(f"{name!r}: loguniform needs low > 0, got {a}")
    return np.exp(rng.uniform(math.log(a), math.log(b), size=n)).tolist()


class RandomDesign(Design):
    """``n`` points drawn from ``numpy.random.default_rng(seed)``, field by field in the
    mapping's order (all n draws of the first field, then the second ...).

    A distribution is ``("uniform", low, high)``, ``("loguniform", low, high)``,
    ``("normal", mean, std)``, ``("integers", low, high)`` (inclusive), ``("choice", values)``
    or a frozen ``scipy.stats`` distribution (drawn with ``rvs(size=n, random_state=rng)``).
    """

    def __init__(self, distributions: Mapping[str, Any], n: int, seed: int = 0) -> None:
        if not distributions:
            raise ParameterError("a random design needs at least one distribution")
        if not (isinstance(n, (int, np.integer)) and n >= 1):
            raise ParameterError(f"n must be a positive integer, got {n!r}")
        if not (isinstance(seed, (int, np.integer)) and seed >= 0):
            raise ParameterError(f"seed must be a non-negative integer, got {seed!r}")
        for name in distributions:
            check_axis(name)
        self.distributions = dict(distributions)
        self.n, self.seed = int(n), int(seed)

    @property
    def axes(self) -> tuple[str, ...]:
        return tuple(self.distributions)

    def points(self) -> list[tuple[Scenario | None, dict[str, Any]]]:
        rng = np.random.default_rng(self.seed)
        draws = {k: _draw(k, d, rng, self.n) for k, d in self.distributions.items()}
        return [(None, {k: draws[k][i] for k in draws}) for i in range(self.n)]

    def describe(self) -> dict[str, Any]:
        return {
            "kind": "random",
            "n": self.n,
            "seed": self.seed,
            "distributions": {k: repr(v) for k, v in self.distributions.items()},
        }


class ScenarioList(Design):
    """Explicit scenarios, each with optional controller parameters (``ctrl.`` axes)."""

    def __init__(
        self, scenarios: Sequence[Scenario], params: Sequence[Mapping[str, Any]] | None = None
    ) -> None:
        scenarios = list(scenarios)
        if not scenarios:
            raise ParameterError("a scenario list needs at least one Scenario")
        for i, s in enumerate(scenarios):
            if not isinstance(s, Scenario):
                raise ParameterError(f"scenarios[{i}] must be a Scenario, got {type(s).__name__}")
        plist = [dict(p) for p in params] if params is not None else [{} for _ in scenarios]
        if len(plist) != len(scenarios):
            raise ParameterError(
                f"params needs one mapping per scenario ({len(scenarios)}), got {len(plist)}"
            )
        for p in plist:
            for k in p:
                if not k.startswith(CTRL_PREFIX):
                    raise ParameterError(f"scenario-list params must be 'ctrl.' axes, got {k!r}")
        self.scenarios, self.params = scenarios, plist

    @property
    def axes(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(k for p in self.params for k in p))

    def points(self) -> list[tuple[Scenario | None, dict[str, Any]]]:
        return [(s, dict(p)) for s, p in zip(self.scenarios, self.params, strict=True)]

    def describe(self) -> dict[str, Any]:
        return {"kind": "scenarios", "names": [s.name for s in self.scenarios]}


def as_design(
    design: Design | Mapping[str, Any] | Sequence[Scenario], n: int | None, seed: int
) -> Design:
    """A :class:`Design` from what ``sweep`` accepts: a design, a mapping (a grid of value lists,
    or with ``n`` a random design of distributions) or a list of scenarios."""
    if isinstance(design, Design):
        if n is not None:
            raise ParameterError("n is only used with a mapping of distributions")
        return design
    if isinstance(design, Mapping):
        return Grid(design) if n is None else RandomDesign(design, n, seed)
    if isinstance(design, (list, tuple)):
        if n is not None:
            raise ParameterError("n is only used with a mapping of distributions")
        return ScenarioList(design)
    raise ParameterError(
        f"design must be a Design, a mapping of axes or a list of Scenarios, "
        f"got {type(design).__name__}"
    )


def expand(
    design: Design,
    base: Scenario | Mapping[str, Any] | None = None,
    seed: int = 0,
    repeats: int = 1,
) -> list[Episode]:
    """The episodes of a design: every point × replicate, with its scenario and id.

    ``base`` is a Scenario (its fields replaced by the point's) or a mapping of fixed axis
    values (line parameters, Scenario fields, ``ctrl.`` parameters) that points override.
    A point whose scenario is invalid raises here, before anything runs.
    """
    if not (isinstance(repeats, (int, np.integer)) and 1 <= repeats <= 100_000):
        raise ParameterError(f"repeats must be an integer in [1, 100000], got {repeats!r}")
    if not (isinstance(seed, (int, np.integer)) and seed >= 0):
        raise ParameterError(f"seed must be a non-negative integer, got {seed!r}")
    fixed: dict[str, Any] = {}
    base_scn: Scenario | None = None
    if isinstance(base, Scenario):
        base_scn = base
    elif isinstance(base, Mapping):
        for k in base:
            check_axis(k)
        fixed = {k: _plain(v) for k, v in base.items()}
    elif base is not None:
        raise ParameterError(f"base must be a Scenario, a mapping or None, got {base!r}")
    episodes: list[Episode] = []
    for explicit, point in design.points():
        values = {**fixed, **point}
        params = {k[len(CTRL_PREFIX) :]: v for k, v in values.items() if k.startswith(CTRL_PREFIX)}
        sim_values = {k: v for k, v in values.items() if not k.startswith(CTRL_PREFIX)}
        if explicit is not None:
            scn = explicit.replace(**{k: v for k, v in sim_values.items() if k in SCENARIO_FIELDS})
        else:
            scn = build_scenario(sim_values, base_scn)
        for r in range(int(repeats)):
            s = int(seed) + r
            episodes.append(
                Episode(len(episodes), episode_id(scn, params, s), scn, params, values, s)
            )
    return episodes
