"""Progress bars for long collection calls: ``progress=True``, or by itself in a notebook.

The collection functions take ``progress`` as a callable (``f(done, total)``; the mean:
``f(evaluations, F)``). Besides a callable they accept ``True`` (a tqdm bar, which picks
its notebook widget or its terminal form by itself: ``tqdm.auto``) and ``False`` (none);
left at ``None`` a bar is shown when the call runs in a Jupyter kernel and tqdm is
installed, and nothing otherwise. tqdm is optional (``pip install morph-app[notebook]``).
"""

from __future__ import annotations

import sys

from ..core.errors import InputError

__all__ = ["as_progress", "check_callbacks", "in_notebook", "PairBar", "MeanBar"]


def check_callbacks(progress, cancel) -> None:
    """Refuse a ``progress`` that cannot be called or a ``cancel`` without ``is_set()``."""
    if progress is not None and not callable(progress):
        raise InputError("progress must be callable as f(done, total)")
    if cancel is not None and not hasattr(cancel, "is_set"):
        raise InputError("cancel must have an is_set() method (e.g. threading.Event)")


def in_notebook() -> bool:
    """Whether this runs in a Jupyter kernel (IPython's ZMQ shell), without importing it."""
    ipython = sys.modules.get("IPython")
    if ipython is None:
        return False
    shell = ipython.get_ipython() if hasattr(ipython, "get_ipython") else None
    return type(shell).__name__ == "ZMQInteractiveShell"


def _tqdm(asked: bool):
    try:
        from tqdm.auto import tqdm
    except ImportError:
        if asked:
            raise InputError("progress=True draws a tqdm bar, and tqdm is not installed: "
                             "pip install tqdm") from None
        return None
    return tqdm


class PairBar:
    """``progress(done, total)`` as a tqdm bar, closed once ``done == total``."""

    def __init__(self, tqdm, what: str, unit: str = "pair"):
        self._tqdm, self.what, self.unit = tqdm, what, unit
        self.bar = None

    def __call__(self, done: int, total: int) -> None:
        if self.bar is None:
            self.bar = self._tqdm(total=total, desc=self.what, unit=self.unit,
                                  initial=done)
        else:
            self.bar.update(done - self.bar.n)
        if done >= total:
            self.close()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


class MeanBar:
    """``progress(evaluations, F)`` as a tqdm counter of alignment passes showing ``F``."""

    def __init__(self, tqdm, what: str = "mean"):
        self.bar = tqdm(desc=what, unit="pass")

    def __call__(self, evaluations: int, value: float) -> None:
        self.bar.update(evaluations - self.bar.n)
        self.bar.set_postfix_str(f"F = {value:.4g}", refresh=True)

    def close(self) -> None:
        self.bar.close()


def as_progress(progress, what: str, kind: type = PairBar):
    """The callable a collection function reports to: ``progress`` itself, a new bar of
    ``kind`` (``progress=True``, or ``None`` in a notebook), or None (``False``)."""
    if progress is True or (progress is None and in_notebook()):
        tqdm = _tqdm(asked=progress is True)
        return None if tqdm is None else kind(tqdm, what)
    if progress is False:
        return None
    return progress
