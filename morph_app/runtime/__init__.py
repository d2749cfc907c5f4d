"""The one runtime for work off the UI thread (Qt-free, below ``model`` and ``gui``).

- :mod:`~morph_app.runtime.cancel`: :class:`CancelToken`, the byte the kernels read.
- :mod:`~morph_app.runtime.spawn`: every worker process starts with ``spawn``; the guard
  check for a user's main script.
- :mod:`~morph_app.runtime.worker`: ``call(fn, args, kwargs, cancel=, progress=)`` in the
  calling thread (:class:`InThread`) or a warm worker process (:class:`WarmWorker`).
- :mod:`~morph_app.runtime.pool`: chunks of independent calls on local processes or a Dask
  client (the collections' jobs).
"""

from .cancel import CancelToken
from .worker import CANCEL, PROGRESS, InThread, WarmWorker, WorkerStopped, WorkerUnavailable

__all__ = ["CancelToken", "InThread", "WarmWorker", "WorkerStopped", "WorkerUnavailable",
           "CANCEL", "PROGRESS"]
