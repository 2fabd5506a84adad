"""csot-eval end to end on a two-episode configuration: summary files, a video with the instruction, a valid
submission (CleanRL-style CLI test)."""

from __future__ import annotations

import json
import os

import imageio.v2 as imageio
import numpy as np

from csot_bench.episodes.lists import load_list
from csot_bench.eval.cli import main
from csot_bench.leaderboard.validate import validate_file


def test_cli_end_to_end_with_video_and_submission(tmp_path, capsys):
    out, sub = str(tmp_path / "run"), str(tmp_path / "sub.json")
    args = [
        "--agent",
        "scripted",
        "--suite",
        "object",
        "--split",
        "train",
        "--episodes",
        "2",
        "--out",
        out,
        "--video",
        "--video-episodes",
        "1",
        "--image-size",
        "64",
        "--no-progress",
        "--submit",
        sub,
    ]
    assert main(args) == 0
    text = capsys.readouterr().out
    assert "privileged | scripted" in text and "object    train" in text and "privileged: true" in text
    for name in (
        "config.json",
        "results.jsonl",
        "summary.json",
        "summary_by_task.csv",
        "summary_factors.csv",
        "table1.txt",
        "generalization_axes.png",
        "generalization_levels.png",
    ):
        assert os.path.getsize(os.path.join(out, name)) > 0, name
    records = [json.loads(line) for line in open(os.path.join(out, "results.jsonl"))]
    second = len(load_list("object", "train")) // 2  # --episodes 2 plays every len/2-th episode
    assert [r["id"] for r in records] == ["object_train/0000", f"object_train/{second:04d}"]
    assert records[0]["video"] == "object_train_0000.mp4" and "video" not in records[1]
    frames = imageio.mimread(os.path.join(out, "videos", records[0]["video"]))
    assert len(frames) >= records[0]["steps"] and frames[0].shape[0] >= 64 + 14
    band = np.asarray(frames[0][:14], dtype=float)
    assert band.max() > 200 and np.median(band) < 30  # white instruction text on a black band
    s = validate_file(sub)
    assert s["privileged"] is True and s["total"]["episodes"] == 2 and s["config"]["episodes"] == 2
    assert s["episode_lists"]["checksums"].keys() == {"object_train"}
