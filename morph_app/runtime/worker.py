"""Calls run off this process's GIL in a warm worker process.

A :class:`WarmWorker` is one backend of the runtime's one interface
(:mod:`morph_app.runtime.runner`: ``submit``/``call``/``stop``/``close``, as
:class:`~morph_app.runtime.runner.InThread` and the pools have it); its ``call(fn, args,
kwargs, cancel=, progress=)`` blocks the calling thread (a job thread, never the UI thread)
and returns ``fn(*args, **kwargs)``, run in one long-lived child process, started with
``spawn`` (:mod:`morph_app.runtime.spawn`) over a ``multiprocessing`` pipe, after an
initializer (which loads the numba kernels, say) ran there once. References in the value to
an argument, or to a field of a dataclass argument, come back as the caller's own objects,
so ``output.request is request`` holds as it does in a thread.

Keyword arguments given as :data:`CANCEL` or :data:`PROGRESS` become the call's cancel
token and a callback whose arguments reach the caller's ``progress`` (as one tuple). What
``fn`` raises is raised in the caller (an ``InputError`` stays one).

Cancel: a worker owns a shared :class:`~morph_app.runtime.cancel.CancelToken` (one byte of
shared memory), cleared before each call; the child passes it as :data:`CANCEL`, so its
kernels poll that byte. A caller's ``CancelToken`` is linked to it for the call: the UI
thread's ``set()`` writes the byte, one step. Any other ``is_set()`` object is looked at
every :data:`POLL_S` while the call runs.

The one "worker died" rule: a child that ends under a call (killed, out of memory) makes
the call raise :class:`WorkerStopped` (``Cancelled`` if it was cancelled or aborted), and
the next call starts a new child. :class:`WorkerUnavailable`: none could be started.
"""

from __future__ import annotations

import dataclasses
import enum
import io
import os
import pickle
import sys
import threading
import time
import traceback
from collections.abc import Callable
from concurrent.futures import Future
from contextlib import nullcontext
from multiprocessing.connection import wait as wait_ready_objects
from typing import Any

from ..core.errors import Cancelled, InputError, InternalError
from .cancel import CancelToken, TaggedFuture
from .runner import (
    CANCEL,
    POLL_S,
    PROGRESS,
    InThread,
    Runner,
    WorkerStopped,
    WorkerUnavailable,
    bind_placeholders,
)
from .spawn import context, ignore_interrupts, require_guard

__all__ = ["WarmWorker", "InThread", "WorkerStopped", "WorkerUnavailable", "CANCEL",
           "PROGRESS", "bind_placeholders", "POLL_S"]

_IDLE_S = 0.25  # a call with a CancelToken needs no polling: it looks at its child this often

# values that are equal whenever they are identical: never worth a reference back
_PLAIN = (int, float, complex, bool, str, bytes, type(None), enum.Enum)


# -- pickling with references back to the caller's arguments ----------------------------------
def _references(args: tuple) -> dict[int, tuple]:
    """``id`` of each argument and each field of a dataclass argument → a key the caller
    resolves on its own arguments (:func:`_resolve`)."""
    keep: dict[int, tuple] = {}
    for i, arg in enumerate(args):
        if isinstance(arg, _PLAIN):
            continue
        if dataclasses.is_dataclass(arg) and not isinstance(arg, type):
            for f in dataclasses.fields(arg):
                value = getattr(arg, f.name)
                if not isinstance(value, _PLAIN):
                    keep.setdefault(id(value), ("field", i, f.name))
        keep[id(arg)] = ("arg", i)
    return keep


def _resolve(key: tuple, args: tuple):
    if key[0] == "arg":
        return args[key[1]]
    return getattr(args[key[1]], key[2])


class _KeepingPickler(pickle.Pickler):
    def __init__(self, file, keep: dict[int, tuple]):
        super().__init__(file, protocol=pickle.HIGHEST_PROTOCOL)
        self._keep = keep

    def persistent_id(self, obj):
        return self._keep.get(id(obj))


class _RestoringUnpickler(pickle.Unpickler):
    def __init__(self, file, args: tuple):
        super().__init__(file)
        self._args = args

    def persistent_load(self, pid):
        return _resolve(pid, self._args)


def _dumps(message: tuple, keep: dict[int, tuple] | None = None) -> bytes:
    buf = io.BytesIO()
    _KeepingPickler(buf, keep or {}).dump(message)
    return buf.getvalue()


def _error_message(number: int | None, exc: BaseException) -> bytes:
    """An exception as a message of call ``number``; one that cannot be pickled arrives as
    InternalError."""
    try:
        return _dumps(("error", number, exc))
    except Exception:  # any pickling failure: send its description instead
        return _dumps(("error", number, InternalError(f"{type(exc).__name__}: {exc}")))


# -- the child ---------------------------------------------------------------------------------
class _Either:
    """Set once either of two cancels is (``submit``'s own token, a caller's event)."""

    def __init__(self, token: CancelToken, other):
        self.token, self.other = token, other

    def is_set(self) -> bool:
        if self.other.is_set():
            self.token.set()
        return self.token.is_set()


def _child_main(conn, cancel: CancelToken, initializer, initargs: tuple) -> None:
    """The worker's loop: run the initializer, then calls until ``stop`` or the pipe closes.

    ``initializer(notify, *initargs)`` may call ``notify(kind, payload)`` to tell the caller
    something before it is ready; what it returns reaches the caller as the ready value.
    """
    ignore_interrupts()
    try:
        def notify(kind: str, payload=None) -> None:
            conn.send_bytes(_dumps(("notice", None, (kind, payload))))

        ready = initializer(notify, *initargs) if initializer is not None else None
        conn.send_bytes(_dumps(("ready", None, ready)))
        number = [0]

        # every message names its call, so that one the caller gave up on is never taken
        # for the answer to the next
        def send_progress(*item):
            conn.send_bytes(_dumps(("progress", number[0], item)))

        while True:
            try:
                message = conn.recv()
            except (EOFError, OSError):
                return  # the parent is gone
            except Exception as exc:  # a call that cannot be read: say so
                reply = _error_message(None, InternalError(f"cannot read the call: {exc}"))
            else:
                if message[0] == "stop":
                    return
                number[0] = message[1]
                reply = _run_call(message, cancel, send_progress)
            try:
                conn.send_bytes(reply)
            except OSError:
                return
    finally:
        # it holds no files: skip the second of interpreter teardown (numba, llvmlite), so
        # the parent, which waits for it at exit, ends within a second of closing
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(0)


def _run_call(message: tuple, cancel: CancelToken, send_progress) -> bytes:
    """Run one call in the child; its reply, ready to send."""
    _kind, number, fn, args, kwargs = message
    try:
        value = fn(*args, **bind_placeholders(kwargs, cancel, send_progress))
    except (Cancelled, InputError, OSError) as exc:  # the caller's to report
        return _error_message(number, exc)
    except Exception as exc:  # a bug: shown here, raised in the caller
        traceback.print_exc(file=sys.stderr)
        return _error_message(number, exc)
    try:
        return _dumps(("done", number, value), _references(args))
    except Exception as exc:  # an unpicklable value is a bug
        return _error_message(number, InternalError(f"cannot send the result back: {exc}"))


# -- the caller's side -------------------------------------------------------------------------
class WarmWorker(Runner):
    """One long-lived child process that runs functions for this one (module docstring).

    Parameters
    ----------
    name : str
        For messages.
    initializer : callable, optional
        A module-level ``initializer(notify, *initargs)`` run in each new child before its
        first call (see :func:`_child_main`); its value becomes :attr:`ready_value`.
    initargs : tuple

    Notes
    -----
    Thread-safe: calls from several threads run one after another (a call waiting for its
    turn still honours its cancel flag). The child leaves its loop when this process closes
    the pipe or asks it to stop; :meth:`close` kills a busy one, and no child starts after
    it. Children are daemon processes: one left at exit is ended by ``multiprocessing``.
    """

    def __init__(self, name: str = "worker", initializer: Callable | None = None,
                 initargs: tuple = ()):
        self.name = name
        self.initializer = initializer
        self.initargs = tuple(initargs)
        self._call_lock = threading.Lock()  # one call at a time
        self._lock = threading.Lock()       # guards the fields below
        self._proc = None
        self._conn = None
        self._cancel: CancelToken | None = None  # the child's shared byte
        self._ready = False
        self._ready_value = None
        self._busy = False
        self._closing = False  # close() or abort() killed it: its call was cancelled
        self._closed = False   # close() ran: no child starts any more
        self._calls = 0
        self.starts = 0  # children started so far (a test reads it after a crash)

    # -- lifetime ---------------------------------------------------------------------
    @property
    def alive(self) -> bool:
        with self._lock:
            return self._proc is not None and self._proc.is_alive()

    @property
    def busy(self) -> bool:
        """A call is running in the child."""
        return self._busy

    @property
    def pid(self) -> int | None:
        """The child's process id (None while none runs)."""
        with self._lock:
            return None if self._proc is None else self._proc.pid

    @property
    def process(self):
        """The current child's ``multiprocessing.Process`` (None while none runs)."""
        return self._proc

    @property
    def ready_value(self):
        """What the initializer returned in the current child (None until it is ready)."""
        return self._ready_value

    def _prepare_start(self) -> None:
        """Called under the lock before a child starts (a subclass checks its arguments)."""

    def start(self) -> None:
        """Start the child now, if none runs (returns at once: it initializes by itself).

        Raises
        ------
        WorkerUnavailable
            The child process could not be started, or the main script has no
            ``if __name__ == "__main__":`` guard (a spawned child imports it and would run
            it again).
        Cancelled
            :meth:`close` ran.
        """
        with self._lock:
            if self._closed:
                raise Cancelled(f"the {self.name} process was closed")
            if self._proc is not None and self._proc.is_alive():
                return
            require_guard(self.name)
            self._discard_locked()
            self._closing = False
            self._prepare_start()
            ctx = context()
            try:
                here, there = ctx.Pipe(duplex=True)
                cancel = CancelToken.shared(ctx)
                proc = ctx.Process(target=_child_main, name=f"morph-app {self.name}",
                                   args=(there, cancel, self.initializer, self.initargs),
                                   daemon=True)
                proc.start()
            except OSError as exc:
                raise WorkerUnavailable(f"cannot start the {self.name} process: {exc}") \
                    from exc
            there.close()  # the child holds its end: EOF here once it dies
            self._proc, self._conn, self._cancel = proc, here, cancel
            self._ready, self._ready_value = False, None
            self.starts += 1

    def wait_ready(self, timeout: float | None = None, cancel=None,
                   on_notice: Callable[[str, Any], Any] | None = None) -> bool:
        """Start the child if needed and wait until its initializer returned.

        Returns True then, False if ``timeout`` passed, ``cancel`` was set or the worker was
        closed meanwhile. ``on_notice(kind, payload)`` is called (in this thread) for each
        ``notify`` of the initializer.

        Raises
        ------
        InternalError
            The child died while initializing (WorkerUnavailable: it could not start).
        """
        if not self._acquire(cancel):
            return False
        try:
            return self._wait_ready_locked(timeout, cancel, on_notice)
        except Cancelled:
            return False  # closed meanwhile
        finally:
            self._call_lock.release()

    def _acquire(self, cancel) -> bool:
        """Take the call lock; False if ``cancel`` was set while waiting for it."""
        while not self._call_lock.acquire(timeout=POLL_S):
            if cancel is not None and cancel.is_set():
                return False
        return True

    def _wait_ready_locked(self, timeout, cancel, on_notice=None) -> bool:
        self.start()
        end = None if timeout is None else time.monotonic() + timeout
        while not self._ready:
            if cancel is not None and cancel.is_set():
                return False
            if end is not None and time.monotonic() > end:
                return False
            kind, _number, payload = self._receive((), cancelled=False, wait_s=POLL_S)
            if kind == "ready":
                self._ready, self._ready_value = True, payload
            elif kind == "notice":
                self._on_notice(*payload)
                if on_notice is not None:
                    on_notice(*payload)
            elif kind is not None:
                raise InternalError(f"the {self.name} process sent {kind!r} before 'ready'")
        return True

    def _on_notice(self, kind: str, payload) -> None:
        """A subclass records what the initializer said (called before ``on_notice``)."""

    def request_stop(self) -> None:
        """Ask an idle child to leave its loop and start none again (returns at once; see
        :meth:`close`)."""
        with self._lock:
            self._closed = True
        if self._call_lock.acquire(blocking=False):  # no call is being sent or answered
            try:
                with self._lock:
                    conn = self._conn
                if conn is not None:
                    conn.send(("stop",))
            except OSError:
                pass
            finally:
                self._call_lock.release()

    def close(self, timeout: float = 1.0) -> None:
        """Stop the child for good: asked to stop, killed if it has not within ``timeout``
        seconds (at once if a call runs, or while it still initializes: it reads the
        request only after that). No child starts afterwards."""
        self.request_stop()
        with self._lock:
            proc, busy = self._proc, self._busy or not self._ready
            self._closing = True
        if proc is None:
            return
        proc.join(0 if busy else timeout)
        if proc.exitcode is None:
            proc.kill()
            proc.join(timeout)
        with self._lock:
            if self._proc is proc and not self._busy:
                self._discard_locked()

    def abort(self) -> bool:
        """Kill the child if a call is running in it (a window closes while a long kernel
        overruns its cancel check); the call then raises. Returns whether it killed."""
        with self._lock:
            proc, busy = self._proc, self._busy
        if proc is None or not busy or not proc.is_alive():
            return False
        self._closing = True
        proc.kill()
        return True

    def _discard_locked(self) -> None:
        if self._conn is not None:
            self._conn.close()
        if self._proc is not None:
            if self._proc.is_alive():
                self._proc.kill()
            self._proc.join()
        self._proc = self._conn = self._cancel = None
        self._ready, self._ready_value = False, None

    # -- calls ------------------------------------------------------------------------
    def submit(self, fn: Callable, args: tuple = (), kwargs: dict | None = None, *,
               cancel=None, progress: Callable[[tuple], Any] | None = None) -> Future:
        """:meth:`call` in a daemon thread of its own; a future of its value (calls run one
        after another: the child has one thread of work)."""
        future = TaggedFuture()
        # what stop() sets: the caller's token itself, or one of the call's own
        token = cancel if isinstance(cancel, CancelToken) else CancelToken()
        future.runtime_cancel = token
        either = token if cancel is None or cancel is token else _Either(token, cancel)

        def run():
            if not future.set_running_or_notify_cancel():
                return
            try:
                future.set_result(self.call(fn, args, kwargs, cancel=either,
                                            progress=progress))
            except Exception as exc:  # the future carries it to the caller
                future.set_exception(exc)

        threading.Thread(target=run, name=f"morph-app {self.name} call", daemon=True).start()
        return future

    def call(self, fn: Callable, args: tuple = (), kwargs: dict | None = None,
             cancel=None, progress: Callable[[tuple], Any] | None = None):
        """Run ``fn(*args, **kwargs)`` in the child and return its value.

        Parameters
        ----------
        fn : callable
            A module-level function (it is pickled by name).
        args : tuple
        kwargs : dict, optional
            Values :data:`CANCEL` and :data:`PROGRESS` are replaced in the child.
        cancel : CancelToken or object with ``is_set()``, optional
            Once set, the child's token is set too (a call still waiting for its turn gives
            up).
        progress : callable, optional
            ``progress(item)``, ``item`` the tuple of arguments of one callback in the child.

        Raises
        ------
        Whatever ``fn`` raised; Cancelled or WorkerStopped if the child died meanwhile,
        WorkerUnavailable if it could not be started.
        """
        kwargs = dict(kwargs or {})
        args = tuple(args)
        if not self._acquire(cancel):
            raise Cancelled(f"cancelled while waiting for the {self.name} process")
        try:
            if not self._wait_ready_locked(None, cancel):
                raise Cancelled(f"cancelled while the {self.name} process was being prepared")
            return self._call_locked(fn, args, kwargs, cancel, progress)
        finally:
            self._call_lock.release()

    def _call_locked(self, fn, args, kwargs, cancel, progress):
        with self._lock:
            conn, token = self._conn, self._cancel
            self._calls += 1
            number = self._calls
            self._busy = True
        token.clear()  # before the call is sent: a cancel of the last call stays there
        linked = isinstance(cancel, CancelToken)
        answered = False
        try:
            with cancel.linked(token.flag) if linked else nullcontext():
                try:
                    conn.send(("call", number, fn, args, kwargs))
                except OSError:
                    self._died(conn, cancelled=False)
                while True:
                    if not linked and cancel is not None and cancel.is_set():
                        token.set()
                    kind, of, payload = self._receive(
                        args, cancelled=token.is_set(), wait_s=_IDLE_S if linked else POLL_S)
                    if kind is None or (of is not None and of != number):
                        continue  # silence, or the leftover of an earlier call
                    if kind == "progress":
                        if progress is not None:
                            progress(payload)
                    elif kind == "done":
                        answered = True
                        return payload
                    elif kind == "error":
                        answered = True
                        raise payload
        finally:
            with self._lock:
                self._busy = False
                if not answered and self._conn is conn:
                    # given up before the answer (a callback raised, say): the child is
                    # still at it; a new one serves the next call
                    self._discard_locked()

    def _receive(self, args: tuple, cancelled: bool, wait_s: float
                 ) -> tuple[str | None, int | None, Any]:
        """The child's next message ``(kind, call number, payload)``, or ``(None, None,
        None)`` after ``wait_s`` of silence.

        Raises Cancelled / WorkerStopped if the child has died (or was closed)."""
        with self._lock:
            conn, proc = self._conn, self._proc
        if conn is None or proc is None:
            raise Cancelled(f"the {self.name} process was closed")
        try:
            wait_ready_objects([conn, proc.sentinel], wait_s)
            if not conn.poll(0):
                if not proc.is_alive():
                    self._died(conn, cancelled)
                return None, None, None
            data = conn.recv_bytes()
        except (EOFError, OSError):
            self._died(conn, cancelled)
        try:
            return _RestoringUnpickler(io.BytesIO(data), args).load()
        except Exception as exc:  # a reply this process cannot rebuild
            return "error", None, InternalError(f"cannot read the {self.name} process's "
                                                f"answer: {type(exc).__name__}: {exc}")

    def _died(self, conn, cancelled: bool):
        with self._lock:
            proc = self._proc
            if self._conn is conn:
                self._discard_locked()
            code = proc.exitcode if proc is not None else None
            cancelled = cancelled or self._closing
            self._closing = False
        if cancelled:
            raise Cancelled(f"cancelled (the {self.name} process was stopped)")
        raise self._stopped_error(code)

    def _stopped_error(self, exitcode: int | None) -> WorkerStopped:
        return WorkerStopped(f"the {self.name} process ended with exit code {exitcode}; "
                             "the next call starts a new one")

