"""csot-replay and `csot-data info --verify` read the recorded frames: a corrupt byte in an image dataset is
reported with the demo and the dataset key (exit 1), and an intact file says what was verified."""

from __future__ import annotations

import functools
import shutil

import h5py

from csot_bench.data.cli import main as data_main
from csot_bench.data.integrity import verify_file
from csot_bench.data.replay import main as replay_main
from csot_bench.data.replay import replay_file
from tests.data.fakes import FakeEnv

IMAGE = "data/demo_2/obs/wrist_rgb"


def _corrupt_image(src: str, tmp_path) -> str:
    """A copy of `src` with one byte of the first chunk (frame 0) of IMAGE flipped."""
    bad = str(tmp_path / "corrupt.hdf5")
    shutil.copyfile(src, bad)
    with h5py.File(bad, "r") as f:
        offset = f[IMAGE].id.get_chunk_info(0).byte_offset
    with open(bad, "r+b") as fh:
        fh.seek(offset + 6)
        byte = fh.read(1)
        fh.seek(offset + 6)
        fh.write(bytes([byte[0] ^ 0x01]))
    return bad


def _fake_replay(monkeypatch):
    """csot-replay on the fake simulator."""
    import csot_bench.data.replay as replay

    monkeypatch.setattr(replay, "replay_file", functools.partial(replay.replay_file, make_env=lambda _p: FakeEnv()))


def test_verify_file_reads_every_dataset(small_dataset, tmp_path):
    path, _ = small_dataset
    good = verify_file(path)
    assert len(good) == 9 and all(r.ok and r.frames > 0 and not r.unchecked for r in good)
    assert "obs/wrist_rgb" in good[2].checksummed and "states" in good[2].checksummed
    bad = verify_file(_corrupt_image(path, tmp_path))
    assert [r.demo for r in bad if not r.ok] == ["demo_2"]
    ((key, why),) = bad[2].errors
    assert key == "obs/wrist_rgb" and "row 0" in why


def test_replay_catches_a_corrupt_image(small_dataset, tmp_path, monkeypatch, capsys):
    path, _ = small_dataset
    bad = _corrupt_image(path, tmp_path)
    results = replay_file(bad, make_env=lambda _p: FakeEnv())
    assert results["demo_2"].reproduced and not results["demo_2"].ok  # states fine, frames not
    assert all(d.ok for k, d in results.items() if k != "demo_2")
    states_only = replay_file(bad, make_env=lambda _p: FakeEnv(), frames=False)
    assert all(d.ok and d.frames is None for d in states_only.values())

    _fake_replay(monkeypatch)
    assert replay_main([path]) == 0
    out = capsys.readouterr().out
    assert "9/9 demos reproduced" in out and "frames verified of 9/9" in out and "checksums matched" in out
    assert replay_main([bad]) == 1
    out = capsys.readouterr().out
    assert "corrupt frames: demo_2" in out and "obs/wrist_rgb" in out
    assert replay_main([bad, "--states-only"]) == 0
    assert "images unverified" in capsys.readouterr().out


def test_info_verify_reports_and_fails_on_a_corrupt_image(small_dataset, tmp_path, capsys):
    path, _ = small_dataset
    assert data_main(["info", path]) == 0
    plain = capsys.readouterr().out
    assert data_main(["info", path, "--verify"]) == 0
    out = capsys.readouterr().out
    assert out.startswith(plain) and out != plain
    assert "verified 9 demos" in out and "demo_2: " in out and "checksums matched" in out and "frames of" in out
    bad = _corrupt_image(path, tmp_path)
    assert data_main(["info", bad, "--verify"]) == 1
    out = capsys.readouterr().out
    assert "FAILED demo_2, obs/wrist_rgb: checksum mismatch" in out
    assert "verification FAILED: 1/9 demos" in out and "demo_2 (obs/wrist_rgb)" in out
