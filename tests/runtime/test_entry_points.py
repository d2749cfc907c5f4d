"""Spawn-safe entry points: a spawned worker imports the parent's main module as
``__mp_main__``; ``python -m morph_app`` must then run nothing."""

import runpy
import sys

import pytest

import morph_app.cli
from morph_app.runtime.spawn import main_is_importable


@pytest.fixture
def calls(monkeypatch):
    seen = []
    monkeypatch.setattr(morph_app.cli, "main", lambda *a: seen.append(a) or 0)
    monkeypatch.delitem(sys.modules, "morph_app.__main__", raising=False)
    return seen


def test_python_m_morph_app_imported_by_a_spawned_worker_runs_nothing(calls):
    runpy.run_module("morph_app", run_name="__mp_main__", alter_sys=False)
    assert calls == []


def test_python_m_morph_app_runs_the_command(calls):
    with pytest.raises(SystemExit) as stop:
        runpy.run_module("morph_app", run_name="__main__", alter_sys=False)
    assert stop.value.code == 0 and calls == [()]


def test_a_script_without_the_guard_is_not_importable_by_workers(tmp_path, monkeypatch):
    import types

    script = tmp_path / "job.py"
    script.write_text("import morph_app\nprint('work')\n")
    main = types.ModuleType("__main__")
    main.__file__ = str(script)
    main.__spec__ = None
    monkeypatch.setitem(sys.modules, "__main__", main)
    assert not main_is_importable()
    script.write_text("import morph_app\nif __name__ == '__main__':\n    print('work')\n")
    assert main_is_importable()
