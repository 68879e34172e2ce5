"""Compile CasADi functions to native code once per machine, load them with ``casadi.external``.

This is CasADi's own code-generation route (``CodeGenerator`` → C → shared library →
``external``). The C source is hashed (with the CasADi version and compiler flags); the library
is kept in a cache directory and reused by every later process, so a controller built after
the first one on a machine costs no compilation.

* cache: ``$KDTRANSFER_CACHE_DIR`` or ``$XDG_CACHE_HOME/kdtransfer/kernels``
  (default ``~/.cache/kdtransfer/kernels``); written atomically (safe with parallel processes);
* compiler: ``$CC`` or ``cc``; flags ``-O2 -ffp-contract=off`` (no fused multiply-add, so the
  compiled kernel computes bit for bit what CasADi's interpreter computes);
* ``KDTRANSFER_KERNELS=interpreted`` skips compilation; so does a missing or failing compiler
  (with one logged warning). The interpreted functions give the same numbers, about an order
  of magnitude slower (README gives the measured times).
* an unloadable library in the cache (truncated, foreign) is rebuilt.
"""

from __future__ import annotations

import hashlib
import logging
import os
import shutil
import subprocess
import tempfile
from collections.abc import Sequence
from pathlib import Path

import casadi as ca

log = logging.getLogger(__name__)

FLAGS = ("-O2", "-ffp-contract=off", "-fPIC", "-shared")
MODE_ENV = "KDTRANSFER_KERNELS"
_LOADED: dict[str, Path] = {}  # library file name → the file this process loaded kernels from


def loaded_libraries() -> dict[str, Path]:
    """Library file name → cached library file, for every library this process has loaded
    kernels from (one per kernel name and structure: controllers with different task sets load
    different tick kernels). E.g. to ship the compiled kernels to workers that share no disk:
    copy the files into their :func:`cache_dir`."""
    return dict(_LOADED)


def cache_dir() -> Path:
    """Where compiled kernels are kept (see the module docstring)."""
    env = os.environ.get("KDTRANSFER_CACHE_DIR")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "kdtransfer" / "kernels"


def compiler() -> str | None:
    """Path of the C compiler that will be used, or None when there is none."""
    return shutil.which(os.environ.get("CC", "cc"))


def _build(source: Path, target: Path, cc: str) -> None:
    fd, tmp = tempfile.mkstemp(suffix=".so", dir=target.parent)
    os.close(fd)
    try:
        subprocess.run(
            [cc, *FLAGS, str(source), "-o", tmp, "-lm"],
            check=True,
            capture_output=True,
            text=True,
            timeout=300,
        )
        os.replace(tmp, target)  # atomic: another process sees the old state or the new file
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def compile_functions(name: str, functions: Sequence[ca.Function]) -> list[ca.Function]:
    """Native versions of ``functions`` (same names, inputs and outputs), or the functions
    themselves when compilation is switched off or impossible.

    A library already in the cache is loaded even without a compiler (e.g. one copied there
    from another machine with the same CasADi and the same generated source); a compiler is
    needed only to build a missing or unloadable one."""
    if os.environ.get(MODE_ENV, "compiled") == "interpreted":
        return list(functions)
    cc = compiler()
    try:
        with tempfile.TemporaryDirectory() as tmp:
            gen = ca.CodeGenerator(f"{name}.c", {"with_header": False})
            for f in functions:
                gen.add(f)
            gen.generate(tmp + os.sep)
            source = Path(tmp) / f"{name}.c"
            text = source.read_bytes()
            key = hashlib.sha256(
                text + str(getattr(ca, "__version__", "")).encode() + " ".join(FLAGS).encode()
            ).hexdigest()[:16]
            target = cache_dir() / f"{name}-{key}.so"
            loaded = None
            if target.exists():
                try:
                    loaded = [ca.external(f.name(), str(target)) for f in functions]
                except RuntimeError:
                    # an unloadable library in the cache (truncated, foreign): build it again
                    log.warning("cached kernel library %s could not be loaded: rebuilding", target)
            if loaded is None:
                if cc is None:
                    log.warning(
                        "no C compiler found: kdtransfer kernels run interpreted (about 10x slower)"
                    )
                    return list(functions)
                target.parent.mkdir(parents=True, exist_ok=True)
                _build(source, target, cc)
                loaded = [ca.external(f.name(), str(target)) for f in functions]
            _LOADED[target.name] = target
            return loaded
    except (OSError, subprocess.SubprocessError, RuntimeError) as exc:
        detail = getattr(exc, "stderr", "") or exc
        log.warning("compiling kdtransfer kernels failed (%s): running interpreted", detail)
        return list(functions)
