"""The one reader of a collection on disk: a folder's files and its ``landmarks.json``."""

import json

import numpy as np
import pytest

from morph_app import Curve, InputError
from morph_app.io import save_curve
from morph_app.io.collection_files import (
    LANDMARKS_FILE,
    collection_files,
    folder_files,
    load_item,
    read_landmarks,
)


@pytest.fixture
def folder(tmp_path):
    s = np.linspace(0.0, 1.0, 20)
    for name in ("b.json", "a.csv", "C.NPY"):
        save_curve(tmp_path / name, Curve(np.c_[s, np.sin(3 * s)]))
    (tmp_path / ".hidden.csv").write_text("0,0\n1,1\n")
    (tmp_path / "notes.md").write_text("not a shape")
    (tmp_path / LANDMARKS_FILE).write_text(json.dumps({"a.csv": {"tip": 0.25}}))
    return tmp_path


def test_a_folder_lists_its_curve_files_by_name_without_hidden_ones(folder):
    names = [p.name for p in folder_files(folder)]
    assert names == ["C.NPY", "a.csv", "b.json", LANDMARKS_FILE]  # .json is a curve suffix
    assert [p.name for p in folder_files(folder, skip=(LANDMARKS_FILE,))] == names[:3]
    assert [p.name for p in folder_files(folder, (".csv",))] == ["a.csv"]


def test_collection_files_take_files_as_given_and_folders_by_name(folder, tmp_path):
    got = collection_files([folder / "b.json", folder], (".csv",))
    assert got == [folder / "b.json", folder / "a.csv"]
    with pytest.raises(InputError, match="no such file or folder"):
        collection_files([tmp_path / "nope"])
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(InputError, match="no curve files"):
        collection_files([empty])


def test_landmarks_by_name_path_or_given_name(folder, tmp_path):
    files = folder_files(folder, skip=(LANDMARKS_FILE,))
    assert read_landmarks(folder / LANDMARKS_FILE, files) == [{}, {"tip": 0.25}, {}]
    lm = tmp_path / "lm.json"
    lm.write_text(json.dumps({str(files[0]): {"x": 0.5}, "second": {"y": 0.1}}))
    assert read_landmarks(lm, files, ["first", "second", "third"]) == [
        {"x": 0.5}, {"y": 0.1}, {}]
    lm.write_text(json.dumps({"other.csv": {}}))
    with pytest.raises(InputError, match="not a shape of this folder"):
        read_landmarks(lm, files, member="a shape of this folder")
    for bad, words in (([1], "expected a JSON object"), ({"a.csv": 3}, "must be an object")):
        lm.write_text(json.dumps(bad))
        with pytest.raises(InputError, match=words):
            read_landmarks(lm, files)


def test_an_item_is_a_curve_closed_on_request(folder):
    c = load_item(folder / "a.csv")
    assert isinstance(c, Curve) and not c.closed
    assert load_item(folder / "a.csv", closed=True).closed
