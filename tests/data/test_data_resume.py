"""Crash safety: kill -9 and resume, argument mismatches, a full disk, and the deterministic attempt plan."""

from __future__ import annotations

import errno
import json
import os
import signal
import subprocess
import sys
import time

import h5py
import numpy as np
import pytest
from datagen_helpers import FAKE, TASKS, expected_demos, make_config

from csot_bench.data import assemble, generate, staging, writer
from csot_bench.data.generate_config import GenerateConfig

# Creation time; worker count and attempt log of the run; the source hash (colleagues edit the env meanwhile).
_VOLATILE_ATTRS = {"created", "generation_run", "code_fingerprint"}


def assert_same_dataset(a: str, b: str) -> None:
    """Every dataset and attribute equal, except the creation time and the run's own log."""
    with h5py.File(a, "r") as fa, h5py.File(b, "r") as fb:
        assert {k: v for k, v in fa.attrs.items() if k not in _VOLATILE_ATTRS} == {
            k: v for k, v in fb.attrs.items() if k not in _VOLATILE_ATTRS
        }
        names_a, names_b = [], []
        fa.visit(names_a.append)
        fb.visit(names_b.append)
        assert names_a == names_b
        for name in names_a:
            if isinstance(fa[name], h5py.Dataset):
                np.testing.assert_array_equal(fa[name][()], fb[name][()], err_msg=name)
            assert dict(fa[name].attrs) == dict(fb[name].attrs), name


def _cli(out: str, n: int, workers: int, extra: tuple[str, ...] = ()) -> list[str]:
    return [
        sys.executable,
        "-m",
        "csot_bench.data.generate",
        "--suite",
        "scene",
        "--split",
        "train",
        "--episodes-per-task",
        str(n),
        "--out",
        out,
        "--workers",
        str(workers),
        "--tasks",
        *TASKS,
        "--image-size",
        "16",
        "--seed",
        "7",
        "--no-progress",
        "--collector",
        FAKE,
        *extra,
    ]


def _children(pid: int) -> list[int]:
    kids = []
    for tid in os.listdir(f"/proc/{pid}/task"):
        with open(f"/proc/{pid}/task/{tid}/children") as fh:
            kids += [int(x) for x in fh.read().split()]
    return kids


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] != "Z"
    except FileNotFoundError:
        return False


def _parts(parts_dir: str) -> list[str]:
    if not os.path.isdir(parts_dir):
        return []
    return [n for n in os.listdir(parts_dir) if n.endswith(".h5") or n.endswith(".fail.json")]


def test_kill_9_twice_then_resume_equals_uninterrupted_run(tmp_path):
    n = 4
    reference = make_config(str(tmp_path / "reference.hdf5"), episodes_per_task=n)
    summary = generate.generate(reference, progress=False)
    assert sum(s["failed"] for s in summary.values()) > 0  # failed attempts were dropped and counted

    out = str(tmp_path / "killed.hdf5")
    env = {**os.environ, "CSOT_FAKE_DELAY": "0.15"}
    for kill_after in (3, 8):
        proc = subprocess.Popen(_cli(out, n, 2), env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        deadline = time.monotonic() + 60
        while len(_parts(out + ".parts")) < kill_after:
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline
            time.sleep(0.02)
        workers = _children(proc.pid)
        proc.send_signal(signal.SIGKILL)
        proc.communicate()
        assert not os.path.exists(out)  # never a half-written final file
        deadline = time.monotonic() + 10
        while any(_alive(w) for w in workers):  # orphaned workers notice and exit
            assert time.monotonic() < deadline, "worker processes outlived the killed generator"
            time.sleep(0.1)
        if kill_after == 3:  # a resume with other arguments is refused, naming them
            bad = subprocess.run(_cli(out, n + 1, 2), env=env, capture_output=True, text=True)
            assert bad.returncode == 2
            assert "episodes_per_task: 4 (in the existing run) != 5 (now)" in bad.stderr
    done_before = len(_parts(out + ".parts"))
    assert done_before >= 8
    final = subprocess.run(_cli(out, n, 2), capture_output=True, text=True)
    assert final.returncode == 0, final.stderr
    assert f"resuming {out}.parts" in final.stderr
    assert "wrote" in final.stdout and "failed attempts" in final.stdout
    assert not os.path.exists(out + ".parts")
    assert_same_dataset(reference.out, out)
    with h5py.File(out, "r") as f:  # no demo lost, none duplicated
        seeds = [int(f[f"data/demo_{i}"].attrs["seed"]) for i in range(len(f["data"]))]
    want = [staging.episode_seed(7, task, attempt) for task, attempt, _ in expected_demos(reference)]
    assert seeds == want and len(set(seeds)) == len(seeds) == n * len(TASKS)


def test_resume_with_other_arguments_is_refused(tmp_path):
    out = str(tmp_path / "x.hdf5")
    fd = staging.open_staging(out + ".parts", make_config(out).content_args(TASKS))
    os.close(fd)
    with pytest.raises(staging.ArgumentMismatchError, match=r"seed: 7 .* != 8 .*image_size|image_size.*seed"):
        generate.generate(make_config(out, seed=8, image_size=24), progress=False)
    with pytest.raises(staging.ArgumentMismatchError, match=r"tasks: \['pick_cube', 'push_mug', 'stack_block'\]"):
        generate.generate(make_config(out, tasks=("pick_cube",)), progress=False)
    generate.generate(make_config(out, workers=0, max_attempts_factor=5.0), progress=False)  # not content args


def test_complete_file_with_other_arguments_is_refused(small_dataset):
    path, cfg = small_dataset
    with pytest.raises(staging.ArgumentMismatchError, match="split: 'train' .* != 'test'"):
        generate.generate(make_config(path, split="test"), progress=False)


def test_config_validation_names_the_bad_value(tmp_path):
    with pytest.raises(ValueError, match="episodes_per_task must be >= 1, got 0"):
        make_config(str(tmp_path / "x"), episodes_per_task=0)
    with pytest.raises(ValueError, match="'kitchen'"):
        GenerateConfig(suite="kitchen", split="train", episodes_per_task=1, out="x")


def _enospc(*args, **kwargs):
    raise OSError(errno.ENOSPC, "No space left on device")


def test_full_disk_while_assembling_leaves_no_output_and_resumes(tmp_path, monkeypatch, capsys):
    cfg = make_config(str(tmp_path / "full.hdf5"))
    monkeypatch.setattr(assemble.stats, "write_stats", _enospc)
    code = generate.main(
        [
            "--suite",
            "scene",
            "--split",
            "train",
            "--episodes-per-task",
            "3",
            "--out",
            cfg.out,
            "--workers",
            "0",
            "--tasks",
            *TASKS,
            "--image-size",
            "16",
            "--seed",
            "7",
            "--no-progress",
            "--collector",
            FAKE,
        ]
    )
    assert code == 2
    assert "disk full while writing" in capsys.readouterr().err
    assert not os.path.exists(cfg.out)
    assert [n for n in os.listdir(tmp_path) if n != "full.hdf5.parts"] == []  # no temporary file either
    assert len(_parts(cfg.out + ".parts")) >= 9  # the finished attempts are kept
    monkeypatch.undo()
    generate.generate(cfg, progress=False)
    with h5py.File(cfg.out, "r") as f:
        assert len(f["data"]) == 9 and "stats" in f


def test_full_disk_while_writing_a_part_leaves_no_part(tmp_path, monkeypatch):
    cfg = make_config(str(tmp_path / "full.hdf5"))
    monkeypatch.setattr(writer, "write_demo", _enospc)
    with pytest.raises(writer.DiskFullError, match=r"disk full while writing .*pick_cube\.\d{6}\.h5"):
        generate.generate(cfg, progress=False)
    left = os.listdir(cfg.out + ".parts")
    assert not [n for n in left if n.endswith(".h5") or n.endswith(".tmp")]


def test_plan_selects_first_successes_whatever_the_completion_order():
    outcomes = np.random.default_rng(0).random((20, 60)) < 0.6  # success of attempt a in scenario s
    for s, row in enumerate(outcomes):
        order_rng = np.random.default_rng(100 + s)
        done: dict[int, staging.Attempt] = {}
        running: set[int] = set()
        target, cap = 5, int(order_rng.integers(1, 6))
        while True:
            launch, sel = staging.plan_task(done, running, target, max_attempts=60)
            running |= set(launch[: max(0, cap - len(running))])
            if sel is not None:
                break
            assert running, "plan stalled"
            finished = int(order_rng.choice(sorted(running)))  # any running attempt may finish first
            running.discard(finished)
            done[finished] = staging.Attempt("t", finished, bool(row[finished]), "")
        assert sel == list(np.flatnonzero(row)[:target])


def test_plan_fills_holes_left_by_a_killed_run_and_reports_exhaustion():
    done = {i: staging.Attempt("t", i, True, "") for i in (0, 3)}
    assert staging.plan_task(done, set(), target=2, max_attempts=10) == ([1], None)  # 1 comes before 3
    assert staging.plan_task(done, {1}, target=2, max_attempts=10) == ([], None)  # wait for it
    done[1] = staging.Attempt("t", 1, False, "", "timeout")
    assert staging.plan_task(done, set(), target=2, max_attempts=10) == ([2], None)
    done[2] = staging.Attempt("t", 2, False, "", "timeout")
    assert staging.plan_task(done, set(), target=2, max_attempts=10) == ([], [0, 3])
    launch, sel = staging.plan_task({3: done[3]}, set(), target=2, max_attempts=10)
    assert (launch, sel) == ([0, 1], None)  # attempts 0 and 1 come before 3 and must be run
    fails = {i: staging.Attempt("t", i, False, "", "timeout") for i in range(4)}
    assert staging.plan_task(fails, set(), target=1, max_attempts=4) == ([], None)  # budget spent


def test_seeds_depend_on_task_name_not_position():
    assert staging.episode_seed(0, "pick_cube", 3) == staging.episode_seed(0, "pick_cube", 3)
    seeds = {staging.episode_seed(b, t, a) for b in (0, 1) for t in TASKS for a in range(50)}
    assert len(seeds) == 2 * len(TASKS) * 50 and all(0 <= s < 2**31 for s in seeds)
    assert json.dumps(staging.episode_seed(0, "x", 0))  # a plain int


def test_too_little_free_space_is_refused_before_writing(tmp_path, monkeypatch):
    cfg = make_config(str(tmp_path / "low.hdf5"))
    real = writer.shutil.disk_usage
    monkeypatch.setattr(writer.shutil, "disk_usage", lambda p: real(p)._replace(free=1000))
    with pytest.raises(writer.DiskFullError, match=r"disk full: writing pick_cube\.\d{6}\.h5 needs about"):
        generate.generate(cfg, progress=False)
    assert not [n for n in os.listdir(cfg.out + ".parts") if n.endswith(".h5") or n.endswith(".tmp")]
    monkeypatch.undo()
    generate.generate(cfg, progress=False)
    assert os.path.exists(cfg.out)


def test_leftovers_of_a_run_killed_while_assembling_are_cleaned(tmp_path):
    cfg = make_config(str(tmp_path / "k.hdf5"))
    stale = tmp_path / ".k.hdf5.12345.tmp"
    stale.write_bytes(b"half an hdf5 file")
    os.makedirs(cfg.out + ".parts")
    (tmp_path / "k.hdf5.parts" / ".pick_cube.000000.h5.999.tmp").write_bytes(b"half a part")
    generate.generate(cfg, progress=False)
    assert sorted(os.listdir(tmp_path)) == ["k.hdf5"]
    os.makedirs(cfg.out + ".parts")  # as if killed between the final rename and the clean-up
    assert generate.generate(cfg, progress=False) == {}
    assert sorted(os.listdir(tmp_path)) == ["k.hdf5"]


def test_missing_collector_is_a_clear_error(tmp_path):
    with pytest.raises(ValueError, match="cannot import the collector 'no_such_module:Collector'"):
        generate.generate(make_config(str(tmp_path / "m.hdf5"), collector="no_such_module:Collector"))


class _RaisingCollector:
    """Raises on every episode, like a collector with a bug."""

    def __init__(self, env_id, env_kwargs):
        pass

    def collect(self, task, seed):
        raise RuntimeError("bug in the expert")

    def close(self):
        pass


def test_attempts_that_raised_are_recorded_then_retried_on_resume(tmp_path, monkeypatch):
    cfg = make_config(str(tmp_path / "e.hdf5"), episodes_per_task=1, max_attempts_factor=2.0)
    monkeypatch.setattr(generate.workers, "load_collector_class", lambda spec: _RaisingCollector)
    with pytest.raises(generate.GenerationError, match=r"pick_cube \(0/1 successes in 2 attempts\)"):
        generate.generate(cfg, progress=False)
    with open(os.path.join(cfg.out + ".parts", "pick_cube.000000.fail.json")) as fh:
        assert json.load(fh)["failure"] == "error: RuntimeError: bug in the expert"
    monkeypatch.undo()  # the bug is fixed: the errored attempts run again
    generate.generate(cfg, progress=False)
    with h5py.File(cfg.out, "r") as f:
        assert len(f["data"]) == len(TASKS)


def test_unknown_task_of_the_real_suite_is_refused(tmp_path):
    with pytest.raises(ValueError, match=r"tasks \['fly'\] are not in scene/train/level 2"):
        generate.generate(
            make_config(str(tmp_path / "u.hdf5"), tasks=("push", "fly"), collector=generate.DEFAULT_COLLECTOR),
            progress=False,
        )


def test_resume_under_changed_code_warns(tmp_path, caplog):
    cfg = make_config(str(tmp_path / "c.hdf5"), episodes_per_task=1)
    parts = cfg.out + ".parts"
    os.close(staging.open_staging(parts, cfg.content_args(TASKS)))
    manifest = os.path.join(parts, staging.MANIFEST)
    with open(manifest) as fh:
        payload = json.load(fh)
    assert payload["code"] == staging.code_fingerprint()
    payload["code"] = "0123456789abcdef"
    with open(manifest, "w") as fh:
        json.dump(payload, fh)
    with caplog.at_level("WARNING"):
        generate.generate(cfg, progress=False)
    assert "code changed since" in caplog.text and "0123456789abcdef" in caplog.text
    with h5py.File(cfg.out, "r") as f:
        assert f.attrs["code_fingerprint"] == staging.code_fingerprint()


def test_damaged_part_is_rerun_and_a_concurrent_run_is_refused(tmp_path, monkeypatch):
    reference = make_config(str(tmp_path / "ref.hdf5"))
    generate.generate(reference, progress=False)
    cfg = make_config(str(tmp_path / "r.hdf5"))
    fd = staging.open_staging(cfg.out + ".parts", cfg.content_args(TASKS))
    with pytest.raises(RuntimeError, match="another csot-generate is writing"):
        generate.generate(cfg, progress=False)
    os.close(fd)
    calls, write_demo = [], writer.write_demo

    def fail_on_fourth(*args, **kwargs):  # stop after three parts, as a crash would
        calls.append(1)
        if len(calls) == 4:
            raise OSError(errno.ENOSPC, "No space left on device")
        return write_demo(*args, **kwargs)

    monkeypatch.setattr(writer, "write_demo", fail_on_fourth)
    with pytest.raises(writer.DiskFullError):
        generate.generate(cfg, progress=False)
    monkeypatch.undo()
    parts = sorted(n for n in os.listdir(cfg.out + ".parts") if n.endswith(".h5"))
    assert len(parts) >= 3  # (attempts already submitted when the error came back still finish)
    with open(os.path.join(cfg.out + ".parts", parts[0]), "r+b") as fh:
        fh.truncate(100)  # damaged behind the atomic rename's back (disk corruption)
    generate.generate(cfg, progress=False)
    assert_same_dataset(reference.out, cfg.out)
