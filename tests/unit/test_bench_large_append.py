"""``benchmarks/large.py run --append``: a second run's measurements join a complete run of the same machine.

The appended rows carry their run, the report says when and on which commit that run was made, and a run
made elsewhere, or one that did not finish, is refused rather than mixed in.
"""

from __future__ import annotations

import copy
import json
from pathlib import Path

import pytest

from benchmarks import large

RUN = Path(large.ROOT) / "benchmarks" / "large.json"


def _committed() -> dict:
    return json.loads(RUN.read_text())


def _write(tmp_path: Path, data: dict) -> Path:
    out = tmp_path / "large.json"
    out.write_text(json.dumps(data))
    return out


def _here(data: dict, monkeypatch) -> None:
    monkeypatch.setattr(large, "_machine", lambda: dict(data["machine"], commit="abc"))
    monkeypatch.setattr(large, "_commit", lambda: "abc")


def test_append_refuses_a_missing_file(tmp_path):
    with pytest.raises(SystemExit, match="expected an existing run"):
        large._appendable(tmp_path / "none.json")


def test_append_refuses_an_unfinished_run(tmp_path, monkeypatch):
    data = dict(_committed(), complete=False)
    _here(data, monkeypatch)
    with pytest.raises(SystemExit, match="found an unfinished one"):
        large._appendable(_write(tmp_path, data))


def test_append_refuses_a_run_of_another_machine_and_names_what_differs(tmp_path, monkeypatch):
    data = _committed()
    monkeypatch.setattr(large, "_machine", lambda: dict(data["machine"], scipy="0.0", commit="abc"))
    with pytest.raises(SystemExit, match=r"scipy '1\.\d+\.\d+' there, '0\.0' here"):
        large._appendable(_write(tmp_path, data))


def test_an_appended_run_keeps_the_first_and_marks_its_own_rows(tmp_path, monkeypatch):
    data = _committed()
    _here(data, monkeypatch)
    out = _write(tmp_path, data)
    r = large._Run(out, [4000], tmp_path, append=True)
    assert r.data["measurements"] == data["measurements"]
    assert r.data["sizes"] == sorted(set(data["sizes"]) | {4000})
    gamma = next(m for m in data["measurements"] if m["method"] == "gamma" and m["n"] == 1000)
    rec = dict(copy.deepcopy(gamma), n=4000, run=r.run_index)
    r.data["measurements"].append(rec)
    r.data["appended"][-1].update(minutes=12.0)
    text = large.render(r.data)
    k = len(data.get("appended", [])) + 2  # the first run is run 1, the committed appended ones follow
    assert r.run_index == k
    assert f"| 4000 (run {k}) |" in text
    assert f"Run {k}, appended on the same machine and versions" in text and "commit abc" in text
    assert f"4000 (run {k}); largest n measured 4000" in text  # the gamma* fit names the row it takes
