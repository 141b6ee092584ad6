"""Where a run writes, what another run left there, and what a forced run removes."""

import os
import time

from corridorsb3.learn.outputs import RunOutputs, default_out


def test_another_runs_files_are_taken_unless_this_run_continues_them(tmp_path):
    out = tmp_path / "m.zip"
    staged = RunOutputs(out, ("small", "large"))
    assert [p.name for p in staged.family] == ["m.zip", "m.best.zip", "m.ckpt.zip", "m.small.zip",
                                                "m.small.best.zip", "m.small.ckpt.zip"]
    assert staged.existing() == []
    (tmp_path / "m.small.best.zip").write_bytes(b"x")
    assert staged.existing() == [tmp_path / "m.small.best.zip"]
    assert RunOutputs(out, ("small", "large"), resume=tmp_path / "m.small.best.zip").existing() == []
    assert RunOutputs(out, (), resume=tmp_path / "elsewhere.zip").existing() == []   # an unstaged run has no stage zips
    started = time.time()
    old = tmp_path / "m.small.best.zip"
    os.utime(old, (started - 60, started - 60))
    out.write_bytes(b"new")
    rewritten = tmp_path / "m.best.zip"   # this run's own, written after it started: kept
    rewritten.write_bytes(b"new")
    os.utime(rewritten, (started + 5, started + 5))
    assert staged.stale(started) == [old]


def test_the_default_out_moves_past_another_runs_files(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert default_out("scenarios/networks/two-inflows.yaml") == (tmp_path.joinpath("runs/two-inflows.zip")
                                                                  .relative_to(tmp_path), False)
    (tmp_path / "runs").mkdir()
    (tmp_path / "runs" / "single.ckpt.zip").write_bytes(b"x")
    assert str(default_out("single")[0]) == "runs/single-2.zip" and default_out("single")[1]
    assert str(default_out("single", force=True)[0]) == "runs/single.zip"
