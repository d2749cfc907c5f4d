"""A minimal signal for the Qt-free models (napari's ``EventEmitter`` habit, much smaller)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

__all__ = ["Emitter"]


class Emitter:
    """``connect(callback)``, ``disconnect(callback)``, ``emit(value)``.

    Callbacks run in the order they were connected, synchronously, in the emitting thread
    (the models are only changed from the UI thread).
    """

    __slots__ = ("_callbacks",)

    def __init__(self):
        self._callbacks: list[Callable[[Any], None]] = []

    def connect(self, callback: Callable[[Any], None]) -> Callable[[Any], None]:
        if callback not in self._callbacks:
            self._callbacks.append(callback)
        return callback

    def disconnect(self, callback: Callable[[Any], None]) -> None:
        if callback in self._callbacks:
            self._callbacks.remove(callback)

    def emit(self, value: Any = None) -> None:
        for cb in list(self._callbacks):
            cb(value)
