"""Solves in a separate, pre-warmed Python process, so the window never waits for them.

A solve runs Python between its numba kernels (wrappers, geodesic frames, gradient steps).
In a thread that Python holds the window's GIL, and on two cores the operating system may
also preempt the solver thread while it holds it: ``bench_gui.py``'s 1 ms probe measured
UI-thread stalls of 70-190 ms in which the UI thread ran for a quarter of the time
(docs/design.md §5). A :class:`SolverProcess` is a child Python started with ``spawn``
(forking a process that runs Qt is unsafe) that loads every kernel once and then runs
module-level functions on request:

- :meth:`SolverProcess.call` blocks the calling thread (a job thread, never the UI
  thread) until the child answers, and returns the function's value. References in the
  value to an argument, or to a field of a dataclass argument, come back as the caller's
  own objects, so ``output.request is request`` holds as it does in a thread.
- Keyword arguments given as :data:`CANCEL` or :data:`PROGRESS` become, in the child, an
  event that the caller's ``cancel`` sets and a callback whose arguments reach the caller's
  ``progress``.
- What the function raises is raised in the caller (an ``InputError`` stays one). If the
  child dies, the call raises :class:`~morph_app.core.errors.InternalError` (or
  ``Cancelled`` when it was cancelled) and the next call starts a new child.

Nothing here imports Qt: the GUI owns the processes' lifetime
(:mod:`morph_app.gui.solver_pool`).
"""

from __future__ import annotations

import dataclasses
import enum
import io
import os
import pickle
import select
import signal
import socket
import struct
import subprocess
import sys
import threading
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Any

from ..core.errors import Cancelled, InputError, InternalError

__all__ = ["SolverProcess", "ReadyInfo", "ProcessUnavailable", "SolverStopped", "CANCEL",
           "PROGRESS", "bind_placeholders"]

_POLL_S = 0.02  # how often a waiting call looks at its cancel flag and the child's health


class _Placeholder(enum.Enum):
    CANCEL = "cancel"
    PROGRESS = "progress"


CANCEL = _Placeholder.CANCEL
PROGRESS = _Placeholder.PROGRESS

# values that are equal whenever they are identical: never worth a reference back
_PLAIN = (int, float, complex, bool, str, bytes, type(None), enum.Enum)


class SolverStopped(InternalError):
    """The solver's child process ended under a call (killed, out of memory): not a bug to
    report but a fact to say; the next call starts a new child."""


class ProcessUnavailable(InternalError):
    """The child process could not be started (the caller may run the work itself)."""


@dataclass(frozen=True)
class ReadyInfo:
    """The child's first message: how long loading the kernels took, and whether the numba
    cache was empty (then they were compiled, tens of seconds of CPU)."""

    seconds: float
    cold: bool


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
    except Exception:  # noqa: BLE001 - any pickling failure: send its description instead
        return _dumps(("error", number, InternalError(f"{type(exc).__name__}: {exc}")))


class _CancelFlag:
    """The child's view of the caller's cancel flag: ``is_set()`` like a threading.Event.

    The caller writes the number of the call it cancels to a socket; a number of an older
    call (sent just as that call ended) is ignored. Thread-safe: the DP's cancel watcher
    thread polls it beside the solving thread.
    """

    def __init__(self, sock: socket.socket):
        self._sock = sock
        self._lock = threading.Lock()
        self._buf = b""
        self._seen: set[int] = set()
        self.call = 0

    def is_set(self) -> bool:
        with self._lock:
            while select.select([self._sock], [], [], 0)[0]:
                data = self._sock.recv(4096)
                if not data:
                    break  # the caller is gone; the pipe says so to the main loop
                self._buf += data
            while len(self._buf) >= 4:
                (n,), self._buf = struct.unpack("!I", self._buf[:4]), self._buf[4:]
                self._seen.add(n)
            self._seen = {n for n in self._seen if n >= self.call}
            return self.call in self._seen

    def wait(self, timeout: float | None = None) -> bool:
        end = None if timeout is None else time.monotonic() + timeout
        while not self.is_set():
            left = None if end is None else end - time.monotonic()
            if left is not None and left <= 0:
                return False
            select.select([self._sock], [], [], min(left or 0.05, 0.05))
        return True


def bind_placeholders(kwargs: dict, cancel, progress: Callable) -> dict:
    """``kwargs`` with :data:`CANCEL` and :data:`PROGRESS` replaced by ``cancel`` and
    ``progress`` (in the child, or in a thread that runs the call itself)."""
    return {name: cancel if value is CANCEL else progress if value is PROGRESS else value
            for name, value in kwargs.items()}


def child_main(conn_fd: int, cancel_fd: int, warm: bool | str) -> None:
    """The child's loop: warm up, then run calls until ``stop`` or the pipe closes.

    ``warm``: False (load nothing), True (every kernel) or "open"/"closed" (only those of
    a first solve of that kind: :func:`morph_app.core.warmup_first.warm_first_solve`).
    """
    # Ctrl-C in a terminal reaches the whole process group: the window decides, not us
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    conn = Connection(conn_fd)
    cancel = _CancelFlag(socket.socket(fileno=cancel_fd))
    started = time.perf_counter()
    cold = False
    if warm:
        from ..core import warmup

        cold = warmup.cache_is_cold()
        if cold:  # the window says so while the kernels compile (tens of seconds)
            conn.send_bytes(_dumps(("compiling", None, None)))
        from ..core import warmup_first

        if warm is True:
            # what a first solve needs besides its own DP (the solve process compiles that
            # meanwhile), then the rest
            warmup_first.warm_crossings()
            warmup_first.warm_closed_extras()
            warmup.warm_up()
        else:
            warmup_first.warm_first_solve(warm)
    conn.send_bytes(_dumps(("ready", None, ReadyInfo(time.perf_counter() - started, cold))))

    # every message names its call, so that one the caller gave up on is never taken for
    # the answer to the next
    def send_progress(*item):
        conn.send_bytes(_dumps(("progress", cancel.call, item)))

    while True:
        try:
            message = conn.recv()
        except (EOFError, OSError):
            return  # the parent is gone
        except Exception as exc:  # noqa: BLE001 - a call that cannot be read: say so, go on
            reply = _error_message(None, InternalError(f"cannot read the call: {exc}"))
        else:
            if message[0] == "stop":
                return
            reply = _run_call(message, cancel, send_progress)
        try:
            conn.send_bytes(reply)
        except (BrokenPipeError, OSError):
            return


def _run_call(message: tuple, cancel: _CancelFlag, send_progress) -> bytes:
    """Run one call in the child; its reply, ready to send."""
    _kind, number, fn, args, kwargs = message
    cancel.call = number
    try:
        value = fn(*args, **bind_placeholders(kwargs, cancel, send_progress))
    except (Cancelled, InputError, OSError) as exc:  # the caller's to report
        return _error_message(number, exc)
    except Exception as exc:  # noqa: BLE001 - a bug: shown here, raised in the caller
        traceback.print_exc(file=sys.stderr)
        return _error_message(number, exc)
    try:
        return _dumps(("done", number, value), _references(args))
    except Exception as exc:  # noqa: BLE001 - an unpicklable value is a bug
        return _error_message(number, InternalError(f"cannot send the result back: {exc}"))


# ``-P``: no current directory on the path; the parent's package root goes first only
# when it is not on the path already (a source checkout), so the child runs the same code
_CHILD = ("import sys; r = sys.argv[4]; r in sys.path or sys.path.insert(0, r); "
          "from morph_app.model.solver_process import child_main; "
          "a = sys.argv[3]; child_main(int(sys.argv[1]), int(sys.argv[2]), "
          "a == '1' if a in ('0', '1') else a); "
          # it holds no files: skip the second of interpreter teardown (numba, llvmlite), so
          # the app's process, which waits for it at exit, ends within a second of closing
          "sys.stdout.flush(); sys.stderr.flush(); import os; os._exit(0)")


def _warm_arg(warm: bool | str) -> str:
    if warm is True or warm is False:
        return "1" if warm else "0"
    from ..core.warmup_first import FIRST_SOLVE_KINDS

    if warm not in FIRST_SOLVE_KINDS:
        raise ValueError(f"warm must be True, False or one of {FIRST_SOLVE_KINDS}, "
                         f"got {warm!r}")
    return warm


class SolverProcess:
    """One child Python that runs functions for this process (see the module docstring).

    Parameters
    ----------
    name : str
        For messages.
    warm : bool or {"open", "closed"}
        Load (or compile) every numba kernel before the first call (True), none (False),
        or only those of a first solve of curves of that kind (the others load, or
        compile, on their first call; the app's solve process, see
        :mod:`morph_app.gui.solver_warmup`). May be changed before :meth:`start`.

    Notes
    -----
    Thread-safe: calls from several threads run one after another (a call waiting for its
    turn still honours its cancel flag). The child is a plain ``python -P -c`` subprocess
    (not a ``multiprocessing`` one, which would import the parent's ``__main__`` script
    again), joined by two socket pairs: one for calls and answers, one for cancel requests.
    Every message names its call. The child leaves its loop when this process closes the
    pipe; :meth:`close` (at exit) kills a busy one, and no child starts after it.
    """

    def __init__(self, name: str = "solver", warm: bool | str = True):
        self.name = name
        self.warm = warm
        self._call_lock = threading.Lock()  # one call at a time
        self._lock = threading.Lock()       # guards the fields below
        self._proc: subprocess.Popen | None = None
        self._conn: Connection | None = None
        self._cancel_sock: socket.socket | None = None
        self._ready: ReadyInfo | None = None
        self._busy = False
        self._closing = False  # close() or abort() killed it: its call was cancelled
        self._closed = False   # close() ran: no child starts any more
        self._calls = 0
        self.starts = 0  # children started so far (a test reads it after a crash)
        self.compiling = False  # the child said its numba cache was empty (it compiles)

    # -- lifetime ---------------------------------------------------------------------
    @property
    def alive(self) -> bool:
        with self._lock:
            return self._proc is not None and self._proc.poll() is None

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
    def ready_info(self) -> ReadyInfo | None:
        """Set once the child has loaded its kernels."""
        return self._ready

    def start(self) -> None:
        """Start the child now, if none runs (returns at once: it warms up by itself).

        Raises
        ------
        ProcessUnavailable
            The child process could not be started.
        Cancelled
            :meth:`close` ran.
        """
        with self._lock:
            if self._closed:
                raise Cancelled(f"the {self.name} process was closed")
            if self._proc is not None and self._proc.poll() is None:
                return
            self._discard_locked()
            self._closing = False
            if os.name != "posix":
                raise ProcessUnavailable("solver processes need a POSIX system")
            calls, calls_child = socket.socketpair()
            cancel, cancel_child = socket.socketpair()
            fds = (calls_child.fileno(), cancel_child.fileno())
            # the child imports this very package, wherever it was imported from
            root = str(Path(__file__).resolve().parents[2])
            try:
                proc = subprocess.Popen(
                    [sys.executable, "-P", "-c", _CHILD, str(fds[0]), str(fds[1]),
                     _warm_arg(self.warm), root],
                    pass_fds=fds, stdin=subprocess.DEVNULL)
            except OSError as exc:
                for sock in (calls, calls_child, cancel, cancel_child):
                    sock.close()
                raise ProcessUnavailable(f"cannot start the {self.name} process: {exc}") \
                    from exc
            calls_child.close()  # the child holds its ends: EOF here once it dies
            cancel_child.close()
            self._proc, self._conn = proc, Connection(calls.detach())
            self._cancel_sock = cancel
            self._ready = None
            self.compiling = False  # this child has not said so yet
            self.starts += 1

    def wait_ready(self, timeout: float | None = None,
                   cancel: threading.Event | None = None,
                   on_compiling: Callable[[], Any] | None = None) -> ReadyInfo | None:
        """Start the child if needed and wait until it has loaded its kernels.

        Returns its :class:`ReadyInfo`, or None if ``timeout`` passed, ``cancel`` was set
        or the process was closed meanwhile. ``on_compiling()`` is called (in this
        thread) as soon as the child finds its numba cache empty, before it compiles.

        Raises
        ------
        InternalError
            The child died while warming up (ProcessUnavailable: it could not start).
        """
        if not self._acquire(cancel):
            return None
        try:
            return self._wait_ready_locked(timeout, cancel, on_compiling)
        except Cancelled:
            return None  # closed meanwhile
        finally:
            self._call_lock.release()

    def _acquire(self, cancel) -> bool:
        """Take the call lock; False if ``cancel`` was set while waiting for it."""
        while not self._call_lock.acquire(timeout=_POLL_S):
            if cancel is not None and cancel.is_set():
                return False
        return True

    def _wait_ready_locked(self, timeout, cancel, on_compiling=None) -> ReadyInfo | None:
        self.start()
        end = None if timeout is None else time.monotonic() + timeout
        while self._ready is None:
            if cancel is not None and cancel.is_set():
                return None
            if end is not None and time.monotonic() > end:
                return None
            kind, _number, payload = self._receive((), cancelled=False)
            if kind == "ready":
                self._ready = payload
            elif kind == "compiling":
                self.compiling = True
                if on_compiling is not None:
                    on_compiling()
            elif kind is not None:
                raise InternalError(f"the {self.name} process sent {kind!r} before 'ready'")
        return self._ready

    def request_stop(self) -> None:
        """Ask an idle child to leave its loop (returns at once; see :meth:`close`)."""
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
        seconds (at once if a call runs, or while it still loads its kernels: it reads the
        request only after that). No child starts afterwards."""
        self.request_stop()
        with self._lock:
            proc, busy = self._proc, self._busy or self._ready is None
            self._closing = True
        if proc is None:
            return
        try:
            proc.wait(0 if busy else timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout)
        with self._lock:
            if self._proc is proc and not self._busy:
                self._discard_locked()

    def abort(self) -> bool:
        """Kill the child if a call is running in it (a window closes while a long kernel
        overruns its cancel check); the call then raises. Returns whether it killed."""
        with self._lock:
            proc, busy = self._proc, self._busy
        if proc is None or not busy or proc.poll() is not None:
            return False
        self._closing = True
        proc.kill()
        return True

    def _discard_locked(self) -> None:
        for handle in (self._conn, self._cancel_sock):
            if handle is not None:
                handle.close()
        if self._proc is not None and self._proc.poll() is None:
            self._proc.kill()
        if self._proc is not None:
            self._proc.wait()
        self._proc = self._conn = self._cancel_sock = None
        self._ready = None

    # -- calls ------------------------------------------------------------------------
    def call(self, fn: Callable, args: tuple = (), kwargs: dict | None = None,
             cancel: threading.Event | None = None,
             progress: Callable[[tuple], Any] | None = None):
        """Run ``fn(*args, **kwargs)`` in the child and return its value.

        Parameters
        ----------
        fn : callable
            A module-level function (it is pickled by name).
        args : tuple
        kwargs : dict, optional
            Values :data:`CANCEL` and :data:`PROGRESS` are replaced in the child (see the
            module docstring).
        cancel : threading.Event, optional
            Once set, the child's cancel flag is set too (a call still waiting for its
            turn gives up).
        progress : callable, optional
            ``progress(item)``, ``item`` the tuple of arguments of one callback in the child.

        Raises
        ------
        Whatever ``fn`` raised; Cancelled or InternalError if the child died meanwhile,
        ProcessUnavailable if it could not be started.
        """
        kwargs = dict(kwargs or {})
        args = tuple(args)
        if not self._acquire(cancel):
            raise Cancelled("cancelled while waiting for the solver process")
        try:
            if self._wait_ready_locked(None, cancel) is None:
                raise Cancelled("cancelled while the solvers were being prepared")
            return self._call_locked(fn, args, kwargs, cancel, progress)
        finally:
            self._call_lock.release()

    def _call_locked(self, fn, args, kwargs, cancel, progress):
        with self._lock:
            conn, cancel_sock = self._conn, self._cancel_sock
            self._calls += 1
            number = self._calls
            self._busy = True
        answered = False
        try:
            try:
                conn.send(("call", number, fn, args, kwargs))
            except OSError:
                self._died(conn, cancelled=False)
            forwarded = False
            while True:
                if not forwarded and cancel is not None and cancel.is_set():
                    try:
                        cancel_sock.sendall(struct.pack("!I", number))
                    except OSError:
                        pass  # it died: the next receive says so
                    forwarded = True
                kind, of, payload = self._receive(args, cancelled=forwarded)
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

    def _receive(self, args: tuple, cancelled: bool) -> tuple[str | None, int | None, Any]:
        """The child's next message ``(kind, call number, payload)``, or ``(None, None,
        None)`` after a poll interval of silence.

        Raises Cancelled / InternalError if the child has died (or was closed)."""
        with self._lock:
            conn, proc = self._conn, self._proc
        if conn is None or proc is None:
            raise Cancelled(f"the {self.name} process was closed")
        try:
            if not conn.poll(_POLL_S):
                if proc.poll() is not None and not conn.poll(0):
                    self._died(conn, cancelled)
                return None, None, None
            data = conn.recv_bytes()
        except (EOFError, OSError):
            self._died(conn, cancelled)
        try:
            return _RestoringUnpickler(io.BytesIO(data), args).load()
        except Exception as exc:  # noqa: BLE001 - a reply this process cannot rebuild
            return "error", None, InternalError(f"cannot read the {self.name} process's "
                                                f"answer: {type(exc).__name__}: {exc}")

    def _died(self, conn, cancelled: bool):
        with self._lock:
            proc = self._proc
            if self._conn is conn:
                self._discard_locked()
            code = proc.returncode if proc is not None else None
            cancelled = cancelled or self._closing
            self._closing = False
        if cancelled:
            raise Cancelled("cancelled (the solver process was stopped)")
        raise SolverStopped(f"the solver stopped (restarted; the {self.name} process "
                            f"ended with exit code {code}, the next solve starts a new one)")
