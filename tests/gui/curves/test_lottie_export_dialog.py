"""File ▸ Export to a Lottie animation and an animated SVG, driven through the dialog."""

import json

from morph_app.animation.timing import Timing
from morph_app.examples import load_example
from morph_app.gui.curves.export_dialog import ExportDialog, name_for_format
from morph_app.model.curves.document import Document
from morph_app.model.curves.solve import compute_output

EXPORT_MS = 60000


def _hands_output():
    """The bundled hands example solved as the app solves it (coarse grid)."""
    project = load_example("hands-fingertips")
    doc = Document()
    doc.apply({"source": project.source, "target": project.target,
               "settings": doc.settings.replace(n_samples=50)})
    return compute_output(1, doc.solve_request(with_baseline=False)), project


def _export(dlg, qtbot, fmt: str, out) -> None:
    dlg.fmt.setCurrentIndex(dlg.fmt.findData(fmt))
    dlg.path.setText(str(out))
    dlg.written, dlg.error = [], None
    # the runner reports the result before it is idle again: a new export waits for that
    qtbot.waitUntil(lambda: not dlg.runner.busy, timeout=EXPORT_MS)
    assert dlg.start()
    qtbot.waitUntil(lambda: bool(dlg.written or dlg.error), timeout=EXPORT_MS)
    assert dlg.error is None, dlg.error


def test_dialog_writes_lottie_and_animated_svg_with_the_timing(qtbot, tmp_path):
    output, project = _hands_output()
    dlg = ExportDialog(output, [s0 for s0, _ in project.landmarks], ask=lambda _q: True,
                       timing=Timing("ease-in", hold_start=2, hold_end=1))
    qtbot.addWidget(dlg)
    dlg.n_frames.setValue(6)
    dlg.fps.setValue(12.0)
    dlg.width_.setValue(200)
    dlg.height_.setValue(150)
    # choosing the format gives the name its ending
    dlg.path.setText(str(tmp_path / "morph_frames"))
    dlg.fmt.setCurrentIndex(dlg.fmt.findData("lottie"))
    assert dlg.path.text() == str(tmp_path / "morph.json")
    dlg.fmt.setCurrentIndex(dlg.fmt.findData("animated-svg"))
    assert dlg.path.text() == str(tmp_path / "morph.svg")

    _export(dlg, qtbot, "lottie", tmp_path / "hands.json")
    doc = json.loads((tmp_path / "hands.json").read_text())
    assert doc["fr"] == 12.0 and (doc["w"], doc["h"]) == (200, 150)
    assert doc["op"] == 2 + 6 + 1  # the holds are frames
    keys = doc["layers"][0]["shapes"][0]["it"][0]["ks"]["k"]
    assert keys[0]["h"] == 1 and keys[1]["t"] == 2  # the start hold, then the morph
    assert keys[1]["o"]["y"][0] == 0.0  # ease-in: the morph starts at rest

    dlg.loop.setChecked(True)
    _export(dlg, qtbot, "animated-svg", tmp_path / "hands.svg")
    text = (tmp_path / "hands.svg").read_text()
    assert 'repeatCount="indefinite"' in text and 'calcMode="spline"' in text
    dlg.wait()
    dlg.close()


def test_names_for_the_web_formats():
    assert name_for_format("/x/wave.gif", "lottie") == "/x/wave.json"
    assert name_for_format("/x/wave.json", "animated-svg") == "/x/wave.svg"
    assert name_for_format("/x/wave.svg", "svg") == "/x/wave"  # SVG frames: a folder
    assert name_for_format("/x/wave.svg", "gif") == "/x/wave.gif"
