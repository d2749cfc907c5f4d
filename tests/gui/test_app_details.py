"""Issue 30, the app in the details: exports that never clobber each other, where untitled
work is exported, and the small things a first-time user runs into (each driven here)."""

from pathlib import Path

from app_driver import SOLVE_MS, settle


def _export(qtbot, dlg, out, fmt):
    dlg.fmt.setCurrentIndex(dlg.fmt.findData(fmt))
    dlg.path.setText(str(out))
    dlg.n_frames.setValue(3)
    dlg.width_.setValue(64)
    dlg.height_.setValue(48)
    dlg.written, dlg.error = [], None
    started = dlg.start()
    if started:
        qtbot.waitUntil(lambda: bool(dlg.written or dlg.error), timeout=SOLVE_MS)
        assert dlg.error is None, dlg.error
    return started


def test_an_export_never_rewrites_another_exports_folder(window, qtbot, tmp_path):
    with qtbot.waitSignal(window.sigSolved, timeout=SOLVE_MS):
        window.open_example("fig3-elastic")
    settle(qtbot, window)
    dlg = window.export_dialog()
    out = tmp_path / "frames"
    assert _export(qtbot, dlg, out, "svg")
    before = {f.name: f.read_bytes() for f in out.iterdir()}
    assert "frames.json" in before and len([n for n in before if n.endswith(".svg")]) == 3
    asked = []
    dlg.ask = lambda q: asked.append(q) or False
    assert not _export(qtbot, dlg, out, "png")  # asked, declined: nothing written
    assert "another export" in asked[0] and "SVG" in asked[0] and "frames-2" in asked[0]
    assert {f.name: f.read_bytes() for f in out.iterdir()} == before
    dlg.ask = lambda q: True  # yes: into the new folder it named
    assert _export(qtbot, dlg, out, "png")
    assert dlg.path.text() == str(tmp_path / "frames-2")
    assert len(list((tmp_path / "frames-2").glob("frame_*.png"))) == 3
    assert {f.name: f.read_bytes() for f in out.iterdir()} == before  # untouched
    # the same format again is the old question: replace its own earlier frames
    asked.clear()
    dlg.ask = lambda q: asked.append(q) or False
    assert not _export(qtbot, dlg, out, "svg")
    assert asked and "Replace?" in asked[0] and "another export" not in asked[0]
    dlg.close()


def test_untitled_work_exports_to_a_folder_the_user_sees(window, qtbot, tmp_path):
    with qtbot.waitSignal(window.sigSolved, timeout=SOLVE_MS):
        window.open_example("fig3-elastic")
    settle(qtbot, window)
    assert window.doc.file_path is None  # an example is untitled work
    dlg = window.export_dialog()
    try:
        shown = Path(dlg.path.text())
        assert shown.is_absolute() and shown.parent.is_dir() and not shown.exists()
        assert shown.parent != Path.cwd() or Path.cwd() == Path.home()
    finally:
        dlg.close()
