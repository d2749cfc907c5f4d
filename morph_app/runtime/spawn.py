"""How every worker process of the app and the library starts: ``spawn``, on every platform.

Forking a process that runs Qt or numba's threading layer is unsafe, and ``spawn`` is the
only start method Windows has and macOS's default, so Linux uses it too: the test suite
runs the same path the other platforms do. A spawned process imports the parent's main
module again (as ``__mp_main__``): the console script and ``python -m morph_app`` are
guarded, and :func:`main_is_importable` tells a caller whether a user's script is.
"""

from __future__ import annotations

import multiprocessing
import os
import re
import signal
import sys
import threading
import time
from pathlib import Path

__all__ = ["context", "main_is_importable", "require_guard", "ignore_interrupts",
           "watch_parent", "PARENT_CHECK_SECONDS"]

#: how often a worker checks that the process that started it is still there (seconds)
PARENT_CHECK_SECONDS = 0.5

_GUARD = re.compile(r"if\s+__name__\s*==\s*['\"]__main__['\"]")


def context():
    """The ``multiprocessing`` context every worker process is started with (spawn)."""
    return multiprocessing.get_context("spawn")


def main_is_importable() -> bool:
    """Whether spawned workers can import the main module without rerunning its work.

    A spawned worker imports the main script; one without an ``if __name__ == "__main__":``
    guard would start the whole job again inside every worker. Interactive sessions and
    ``python -m`` modules have nothing to rerun.
    """
    main = sys.modules.get("__main__")
    path = getattr(main, "__file__", None)
    if path is None or getattr(main, "__spec__", None) is not None:
        return True
    try:
        source = Path(path).read_text(encoding="utf-8", errors="replace")
    except OSError:
        return True
    return bool(_GUARD.search(source))


def require_guard(what: str) -> None:
    """The one guard check, before any worker process starts.

    Raises
    ------
    WorkerUnavailable
        The main script has no ``if __name__ == "__main__":`` guard: a spawned ``what``
        would import it and run its work again (the caller runs the work itself).
    """
    if not main_is_importable():
        from .runner import WorkerUnavailable

        raise WorkerUnavailable(
            f"cannot start the {what} process: the main script has no "
            '`if __name__ == "__main__":` guard, which a worker process needs (it imports '
            "the script)")


def ignore_interrupts() -> None:
    """In a worker: Ctrl-C reaches the whole process group; the parent decides (cancels,
    ends its workers), a worker that died of it would only break its pool."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def watch_parent(parent: int) -> None:
    """In a worker: end this process once ``parent`` is gone (killed, crashed), so no
    orphan holds its memory; a daemon thread looks every :data:`PARENT_CHECK_SECONDS`."""
    def watch():
        while True:
            time.sleep(PARENT_CHECK_SECONDS)
            if os.getppid() != parent:
                os._exit(1)

    threading.Thread(target=watch, daemon=True, name="morph-app-parent-watch").start()
