"""executor="ray": a local Ray with 2 CPUs gives the local table; kernels reach workers that
share no kernel cache and have no compiler."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

import kdtransfer as kd
from kdtransfer.control.shared import codegen
from kdtransfer.sweep import install_kernels, kernel_bundle

ray = pytest.importorskip("ray")

BASE = {"force": 2.0, "length": 0.04, "duration": 0.5, "start_height": 0.003, "settle_time": 0.2}
DESIGN = {
    "friction": [0.2, 0.5, 0.8],
    "surface_tilt_deg": [-4.0, 0.0, 4.0],
    "ctrl.force_cap": [15.0],
}


@pytest.mark.slow
def test_ray_gives_the_same_table_as_inline_and_ships_the_kernels(tmp_path):
    cache = tmp_path / "worker-cache"  # the workers' own, empty kernel cache, and no compiler
    env = {"KDTRANSFER_CACHE_DIR": str(cache), "CC": str(tmp_path / "no-compiler")}
    local = kd.sim.sweep(DESIGN, base=BASE, executor="inline", progress=False)
    on_ray = kd.sim.sweep(
        DESIGN,
        base=BASE,
        executor="ray",
        workers=2,
        chunk_size=2,
        out=tmp_path / "sweep",
        progress=False,
        ray_init={"runtime_env": {"env_vars": env}},
    )
    assert not ray.is_initialized()  # the Ray started by the sweep is shut down
    assert len(on_ray) == 9 and not on_ray.errors
    assert on_ray.comparable() == local.comparable()
    shipped = sorted(p.name for p in cache.glob("kdtransfer_tick_nv6-*.so"))
    assert shipped and set(shipped) <= set(kernel_bundle())


def _tiny() -> ca.Function:
    x = ca.SX.sym("x", 2)
    return ca.Function("kd_test_ship", [x], [ca.vertcat(x[0] * x[1], ca.sqrt(x[1]))])


def test_a_shipped_kernel_loads_without_a_compiler(tmp_path, monkeypatch):
    monkeypatch.delenv(codegen.MODE_ENV, raising=False)
    monkeypatch.setenv("KDTRANSFER_CACHE_DIR", str(tmp_path / "driver"))
    codegen.compile_functions("kd_test_ship", [_tiny()])
    bundle = {k: v for k, v in kernel_bundle().items() if k.startswith("kd_test_ship-")}
    assert len(bundle) == 1
    monkeypatch.setenv("KDTRANSFER_CACHE_DIR", str(tmp_path / "worker"))
    monkeypatch.setenv("CC", str(tmp_path / "no-compiler"))
    (f,) = codegen.compile_functions("kd_test_ship", [_tiny()])
    assert f.class_name() == "SXFunction"  # nothing shipped yet: interpreted
    assert [p.name for p in install_kernels(bundle)] == list(bundle)
    (f,) = codegen.compile_functions("kd_test_ship", [_tiny()])
    assert f.class_name() != "SXFunction"
    np.testing.assert_array_equal(np.asarray(f([3.0, 4.0])).ravel(), [12.0, 2.0])
