"""Issue 33 (F5): SIGTERM, Ctrl-C or SIGKILL to ``distances --jobs 2`` leaves no process
behind, and a cache keeps the pairs solved before the signal."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
pytestmark = pytest.mark.skipif(not Path("/proc").is_dir(), reason="reads /proc")


# ``python -m morph_app`` as a terminal starts it: Ctrl-C raises KeyboardInterrupt. A child
# inherits an ignored SIGINT (pytest started as a background job of a script, where the
# shell ignores it), and Python then leaves it ignored.
_AS_FROM_A_TERMINAL = ("import runpy, signal; "
                       "signal.signal(signal.SIGINT, signal.default_int_handler); "
                       "runpy.run_module('morph_app', run_name='__main__', alter_sys=True)")


def _children(pid: int) -> list[int]:
    out = []
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                fields = Path(f"/proc/{d}/stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                out.append(int(d))
    return out


def _running(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.parametrize("how", ["SIGTERM", "SIGINT", "SIGKILL", "group SIGINT",
                                 "group SIGTERM"])
def test_a_signal_leaves_no_worker_behind(tmp_path, how):
    # "group": to the whole process group, as Ctrl-C in a terminal or a service manager does
    group = how.startswith("group ")
    how = how.removeprefix("group ")
    t = np.linspace(0, 1, 200)
    for k in range(12):
        np.savetxt(tmp_path / f"c{k:02d}.csv",
                   np.c_[t, np.sin(2 * np.pi * t * (1 + 0.1 * k)) + 0.1 * np.cos(7 * t * k)],
                   delimiter=",")
    out = tmp_path / "out"
    out.mkdir()
    proc = subprocess.Popen(
        [sys.executable, "-c", _AS_FROM_A_TERMINAL, "distances", str(tmp_path), "--out",
         str(out / "D.csv"), "--jobs", "2", "--samples", "300", "--cache", str(out / "c")],
        cwd=ROOT, stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True,
        start_new_session=group)
    try:
        deadline = time.monotonic() + 60
        while len(_children(proc.pid)) < 2 and time.monotonic() < deadline:
            time.sleep(0.1)
        time.sleep(1.5)  # the workers are solving
        kids = _children(proc.pid)
        assert len(kids) >= 2, "the workers never started"
        if group:
            os.killpg(proc.pid, getattr(signal, how))
        else:
            proc.send_signal(getattr(signal, how))
        rc = proc.wait(timeout=30)  # a guard against a hang, not a timing
        deadline = time.monotonic() + 30
        while any(_running(k) for k in kids) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not any(_running(k) for k in kids)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    err = proc.stderr.read()
    if how == "SIGKILL":
        assert rc == -signal.SIGKILL
        return
    assert rc == {"SIGTERM": 143, "SIGINT": 130}[how], err
    assert err.strip().splitlines()[-1] in ("morph-app: terminated", "morph-app: interrupted")
    assert not (out / "D.csv").exists()
    assert (out / "c").is_file()  # the cache was saved on the way out
