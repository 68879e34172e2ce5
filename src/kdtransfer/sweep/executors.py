"""Where a sweep's chunks of episodes run: this process, a local process pool, or Ray.

Every executor calls ``deliver(rows)`` in the driver as each chunk finishes (in completion
order), so the table grows as work completes.

* ``"inline"`` — one chunk after the other in this process (debugging, tiny sweeps).
* ``"local"`` — a ``concurrent.futures.ProcessPoolExecutor`` of ``workers`` spawned processes
  (never forked: MuJoCo and BLAS threads of the parent stay out); each warms up once (robot
  model, compiled kernels) in its initializer and limits its BLAS/OpenMP thread pools to one
  thread (``threadpoolctl``), as Ray does for a one-CPU task: w workers use w cores.
* ``"ray"`` — one Ray task per chunk (``num_cpus=1``), at most ``workers`` in flight (None: all
  submitted at once, Ray schedules them on the cluster's CPUs). ``address=None`` starts a local
  Ray (``ray.init(num_cpus=workers)``) unless Ray is already initialised;
  ``address="auto"`` or ``"ray://host:10001"`` joins an existing cluster. The driver puts the
  controller factory and its compiled kernel libraries (:func:`~.episode.kernel_bundle`) into
  the object store once; a worker process installs the libraries into its own kernel cache
  before its first episode (workers with no shared disk, or no compiler, load them), then keeps
  its robot model and kernels for every later task. A chunk whose task fails at the Ray level
  (worker died after Ray's retries) becomes error rows. A Ray started here is shut down at the
  end. Ray is the optional extra ``cluster``.
"""

from __future__ import annotations

import multiprocessing
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from kdtransfer.exceptions import KdTransferError, ParameterError
from kdtransfer.sweep.design import Episode
from kdtransfer.sweep.episode import (
    ControllerFactory,
    Row,
    error_row,
    kernel_bundle,
    run_chunk,
    warm_up,
)

EXECUTORS = ("local", "ray", "inline")
RAY_HINT = 'pip install "kdtransfer[cluster]"  (or: pip install "ray>=2.30")'
Deliver = Callable[[list[Row]], None]


class SweepError(KdTransferError, RuntimeError):
    """A sweep could not go on (its finished rows are kept; re-running resumes it)."""


def run_inline(chunks: Sequence[Sequence[Episode]], factory, deliver: Deliver) -> None:
    for chunk in chunks:
        deliver(run_chunk(chunk, factory))


def run_local(chunks: Sequence[Sequence[Episode]], factory, deliver: Deliver, workers: int) -> None:
    first = chunks[0][0] if chunks and chunks[0] else None
    ctx = multiprocessing.get_context("spawn")
    pool = ProcessPoolExecutor(
        max_workers=min(workers, len(chunks)),
        mp_context=ctx,
        initializer=_pool_worker_init,
        initargs=(factory, first),
    )
    try:
        pending = {pool.submit(run_chunk, chunk, factory): chunk for chunk in chunks}
        while pending:
            done, _ = wait(pending, return_when=FIRST_COMPLETED)
            for fut in done:
                pending.pop(fut)
                try:
                    rows = fut.result()
                except BrokenProcessPool as exc:
                    raise SweepError(
                        f"a sweep worker process died ({exc}); the rows written so far are kept, "
                        "run the same sweep again to resume"
                    ) from exc
                deliver(rows)
    except BaseException:
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown(wait=True)


def _pool_worker_init(factory: ControllerFactory | None, first: Episode | None) -> None:
    from threadpoolctl import threadpool_limits

    threadpool_limits(1)  # kept for the process's lifetime
    warm_up(factory, first)


def import_ray() -> Any:
    """The ``ray`` module, or a :class:`ParameterError` saying how to install it."""
    try:
        import ray
    except ImportError:
        raise ParameterError(
            f"executor='ray' needs Ray, which is not installed: {RAY_HINT}"
        ) from None
    return ray


def run_ray(
    chunks: Sequence[Sequence[Episode]],
    factory: ControllerFactory | None,
    deliver: Deliver,
    workers: int | None,
    address: str | None,
    init_kwargs: Mapping[str, Any] | None = None,
) -> None:
    ray = import_ray()
    started = False
    if not ray.is_initialized():
        kwargs: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False}
        if address is None and workers is not None:
            kwargs["num_cpus"] = workers
        else:
            kwargs["address"] = address
        kwargs.update(init_kwargs or {})
        ray.init(**kwargs)
        started = True
    try:
        first = chunks[0][0] if chunks and chunks[0] else None
        warm_up(factory, first)  # compiles the kernels here, so their bytes can be shipped
        bundle_ref = ray.put(kernel_bundle())
        factory_ref = ray.put(factory)
        task = ray.remote(num_cpus=1)(run_chunk)
        cap = len(chunks) if workers is None else workers
        queue = list(chunks)
        pending: dict[Any, Sequence[Episode]] = {}
        try:
            while queue or pending:
                while queue and len(pending) < cap:
                    chunk = queue.pop(0)
                    pending[task.remote(chunk, factory_ref, bundle_ref)] = chunk
                done, _ = ray.wait(list(pending), num_returns=1)
                for ref in done:
                    chunk = pending.pop(ref)
                    try:
                        rows = ray.get(ref)
                    except ray.exceptions.RayError as exc:
                        text = f"RayError: {' '.join(str(exc).split())[:500]}"
                        rows = [error_row(ep, text) for ep in chunk]
                    deliver(rows)
        finally:
            for ref in pending:
                ray.cancel(ref, force=True)
    finally:
        if started:
            ray.shutdown()
