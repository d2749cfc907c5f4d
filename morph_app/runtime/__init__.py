"""The one runtime for work off the UI thread (Qt-free, below ``model`` and ``gui``).

- :mod:`~morph_app.runtime.runner`: the one interface, ``submit(fn, args, kwargs, cancel=,
  progress=)`` → a future, ``call(…)`` → the value, ``stop(future)``, ``close()``; the one
  "worker died" rule (:class:`WorkerStopped`); :class:`InThread`, the calling thread.
- :mod:`~morph_app.runtime.cancel`: :class:`CancelToken`, the byte the kernels read.
- :mod:`~morph_app.runtime.spawn`: every worker process starts with ``spawn``; the one
  guard check for a user's main script (:func:`~morph_app.runtime.spawn.require_guard`).
- :mod:`~morph_app.runtime.worker`: :class:`WarmWorker`, one long-lived process with an
  initializer (the app's solver processes, the warm-up's compile child).
- :mod:`~morph_app.runtime.pools`: :class:`LocalPool` (spawned processes) and
  :class:`DaskPool` (a ``dask.distributed`` client) for many independent calls.
- :mod:`~morph_app.runtime.worker_pool`: the collections' chunked jobs on any of them.
"""

from .cancel import CancelToken
from .pools import DaskCancelToken, DaskPool, LocalPool
from .runner import (
    CANCEL,
    PROGRESS,
    InThread,
    Runner,
    WorkerStopped,
    WorkerUnavailable,
)
from .worker import WarmWorker

__all__ = ["CancelToken", "Runner", "InThread", "WarmWorker", "LocalPool", "DaskPool",
           "DaskCancelToken", "WorkerStopped", "WorkerUnavailable", "CANCEL", "PROGRESS"]
