"""The study folder's point files are written in batches (issue 16: one folder sync per
batch, not three syncs per point) and are all on disk when an evaluation ends or stops."""

from __future__ import annotations

import json

import pytest

from reedsim import case as casemod
from reedsim.studies import evaluate as ev
from reedsim.studies import store as store_mod
from reedsim.studies.study import Study


class _Fake:
    """An executor that finishes each point at once (no cycle), checking the folder as it
    goes; ``stop_after``: raise KeyboardInterrupt after that many points."""

    workers, in_process = 1, True

    def __init__(self, folder, stop_after=None):
        self.folder, self.stop_after, self.seen = folder, stop_after, []

    def run(self, chains, on_done, *, start=None, chained=True):
        for chain in chains:
            for t in chain:
                if self.stop_after is not None and len(self.seen) == self.stop_after:
                    raise KeyboardInterrupt
                self.seen.append(len(list(self.folder.glob("points/*.json"))))
                on_done(ev.Outcome(t.key, t.index, t.point, "ok",
                                   row={"eer_btu_per_wh": 1.0 + t.index, "x": float("nan")}))


def _points(n):
    return [{"operating_point.speed_hz": 40.0 + i} for i in range(n)]


def test_points_reach_the_folder_in_batches(tmp_path, monkeypatch):
    monkeypatch.setattr(store_mod, "FLUSH_POINTS", 3)
    monkeypatch.setattr(store_mod, "FLUSH_SECONDS", 1e9)
    fake = _Fake(tmp_path)
    Study(casemod.load(), tmp_path, executor=fake).evaluate(_points(7))
    # before each point: the files of the full batches of three so far
    assert fake.seen == [0, 0, 0, 3, 3, 3, 6]
    records = [json.loads(p.read_text()) for p in (tmp_path / "points").glob("*.json")]
    assert len(records) == 7   # the last, partial batch at the end of evaluate
    assert all(r["row"]["x"] is None for r in records)   # NaN -> null, as before
    assert not list((tmp_path / "points").glob(".*"))    # no temporary file left


def test_a_stopped_study_keeps_every_finished_point(tmp_path, monkeypatch):
    monkeypatch.setattr(store_mod, "FLUSH_SECONDS", 1e9)
    case = casemod.load()
    with pytest.raises(KeyboardInterrupt):
        Study(case, tmp_path, executor=_Fake(tmp_path, stop_after=4)).evaluate(_points(7))
    assert len(list((tmp_path / "points").glob("*.json"))) == 4
    # a rerun reads them back and computes only the other three
    fake = _Fake(tmp_path)
    study = Study(case, tmp_path, executor=fake)
    study.evaluate(_points(7))
    assert (study.cached, study.computed) == (4, 3)


def test_a_memory_store_writes_nothing(tmp_path):
    fake = _Fake(tmp_path)
    Study(casemod.load(), None, executor=fake).evaluate(_points(3))
    assert not (tmp_path / "points").exists()
