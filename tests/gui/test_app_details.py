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
        qtbot.waitUntil(lambda: bool(dlg.written or dlg.error) and not dlg.runner.busy,
                        timeout=SOLVE_MS)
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


# -- 3: audit verdicts a newcomer can trust ------------------------------------------------
def _open_audited(window, qtbot, name):
    with qtbot.waitSignal(window.audit.sigAudit, timeout=SOLVE_MS,
                          check_params_cb=lambda v: v is not None):
        window.open_example(name)
    settle(qtbot, window)


def test_pairs_that_cost_nothing_read_0_and_draw_no_bar(window, qtbot):
    from morph_app.gui.landmark_audit import BAR_ROLE

    _open_audited(window, qtbot, "fig3-first-to-middle")  # the 5.55e-17 bars
    table = window.landmark_list.table
    for i in range(2):
        assert table.item(i, 4).text() == "0"
        assert table.item(i, 4).data(BAR_ROLE) is None
        assert table.item(i, 3).text() == "matched"


def test_stale_verdicts_are_greyed_until_the_new_audit_lands(window, qtbot):
    from morph_app.gui.landmark_audit import STALE_ROLE
    from morph_app.model import edits

    _open_audited(window, qtbot, "fig3-merge-last")
    table = window.landmark_list.table
    verdict = table.item(1, 3)
    assert verdict.text() == "costs far more!" and not table.item(1, 4).data(STALE_ROLE)
    normal = verdict.foreground().color().name()
    stale_seen, fresh = [], []
    window.audit.sigStale.connect(stale_seen.append)
    window.audit.sigAudit.connect(fresh.append)
    window.push(edits.change_settings(window.doc, lam=150.0))  # a new solve, same pairs
    qtbot.waitUntil(lambda: stale_seen[:1] == [True], timeout=SOLVE_MS)
    assert table.item(1, 4).data(STALE_ROLE) is True
    assert table.item(1, 3).foreground().color().name() != normal
    assert "previous solve" in table.item(1, 4).toolTip()
    qtbot.waitUntil(lambda: any(v is not None for v in fresh), timeout=SOLVE_MS)
    assert stale_seen[-1] is False and not table.item(1, 4).data(STALE_ROLE)
    assert window.audit.view.pairs == tuple((p.s0, p.s1) for p in window.doc.landmarks)
