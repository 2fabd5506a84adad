"""csot-train end to end on a two-step configuration: stages, checkpoints, resume, ablations, DDP on gloo."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tests.agent.fixtures import observation
from trirelvla_agent.policies.trirelvla.modeling_trirelvla import TriRelVLAPolicy
from trirelvla_agent.train.cli import main

ROOT = Path(__file__).resolve().parents[2]
COMMON = ["--batch-size", "4", "--log-every", "1", "--save-every", "1"]


def test_list_agents(capsys):
    assert main(["--list-agents"]) == 0
    assert "trirelvla" in capsys.readouterr().out


def test_all_stages_write_loadable_checkpoints(demo_file, tmp_path):
    out = tmp_path / "run"
    assert (
        main(
            [
                "--data",
                demo_file,
                "--recipe",
                "paper",
                "--stage",
                "all",
                "--steps",
                "2",
                "--output-dir",
                str(out),
                *COMMON,
            ]
        )
        == 0
    )
    for stage in (1, 2, 3):
        assert (out / f"stage{stage}" / "final" / "model.safetensors").is_file()
        rows = [json.loads(x) for x in (out / f"stage{stage}" / "metrics.jsonl").read_text().splitlines()]
        assert [r["step"] for r in rows] == [1, 2] and all(np.isfinite(r["loss"]) for r in rows)
        assert ("loss_object" in rows[0]) == (stage != 1)
    policy = TriRelVLAPolicy.from_pretrained(out / "stage3" / "final")
    assert policy.config.lora_applied
    assert policy.eval().select_action(observation()).shape == (7,)
    assert not list(out.rglob("*.pt")) and not list(out.rglob("*.bin")) and not list(out.rglob("*.pkl"))


def test_resume_continues_where_it_stopped(demo_file, tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    args = ["--data", demo_file, "--stage", "2", *COMMON]
    main([*args, "--steps", "3", "--output-dir", str(a)])
    main([*args, "--steps", "3", "--output-dir", str(b)])
    for p in ("final",):  # interrupt b after step 2 (its step_2 checkpoint is the latest)
        for f in (b / "stage2" / p).iterdir():
            f.unlink()
        (b / "stage2" / p).rmdir()
    main([*args, "--steps", "3", "--output-dir", str(b), "--resume"])
    la = [json.loads(x)["loss"] for x in (a / "stage2" / "metrics.jsonl").read_text().splitlines()]
    lb = [json.loads(x)["loss"] for x in (b / "stage2" / "metrics.jsonl").read_text().splitlines()]
    assert lb[:2] + lb[3:] == la  # b's log: steps 1, 2, (3 before the interruption), 3 after resuming
    np.testing.assert_allclose(lb[-1], la[-1], rtol=1e-5)


def test_ablation_flag_and_overrides(demo_file, tmp_path, capsys):
    out = tmp_path / "abl"
    main(
        [
            "--data",
            demo_file,
            "--stage",
            "2",
            "--steps",
            "1",
            "--output-dir",
            str(out),
            "--ablation",
            "no_graph",
            "--set",
            "bottleneck_tokens=2",
            *COMMON,
        ]
    )
    cfg = json.loads((out / "stage2" / "final" / "config.json").read_text())
    assert cfg["use_graph"] is False and cfg["bottleneck_tokens"] == 2
    assert main(["--data", demo_file, "--ablation", "nonsense", "--output-dir", str(out)]) == 2
    assert "unknown ablation" in capsys.readouterr().err


def _without_depth(demo_file: str, path: Path) -> str:
    """A copy of the demo file without depth and camera parameters (csot-generate without --depth)."""
    import shutil

    import h5py

    shutil.copy(demo_file, path)
    with h5py.File(path, "a") as f:
        for demo in f["data"].values():
            for key in [k for k in demo["obs"] if k.endswith(("_depth", "_intrinsics", "_extrinsics"))]:
                del demo["obs"][key]
    return str(path)


@pytest.mark.parametrize(
    "case, args, message",
    [
        ("agent", ["--agent", "nope"], "unknown agent 'nope'"),
        ("set", ["--set", "no_such_field=1"], "--set: unknown field(s) ['no_such_field']"),
        ("data", ["--data", "missing.hdf5"], "data files not found"),
        ("no data", [], "--data"),
        ("depth", ["--data", "NODEPTH"], "csot-generate --depth"),
    ],
)
def test_user_errors_end_in_one_line(case, args, message, demo_file, tmp_path, capsys):
    if case == "depth":
        args = ["--data", _without_depth(demo_file, tmp_path / "rgb.hdf5")]
    elif case == "set":
        args = ["--data", demo_file, *args]
    assert main([*args, "--output-dir", str(tmp_path / "out"), "--steps", "1"]) == 2
    err = capsys.readouterr().err.strip()
    last = err.splitlines()[-1]
    assert last.startswith("csot-train: ") and message in last and "Traceback" not in err, err


def test_data_parallel_two_cpu_processes_on_gloo(demo_file, tmp_path):
    out = tmp_path / "ddp"
    env = {**os.environ, "PYTHONPATH": str(ROOT), "OMP_NUM_THREADS": "1", "HF_HUB_OFFLINE": "1"}
    torchrun = Path(sys.executable).with_name("torchrun")
    cmd = [
        str(torchrun),
        "--nproc_per_node",
        "2",
        "--master_port",
        "29533",
        "-m",
        "trirelvla_agent.train.cli",
        "--data",
        demo_file,
        "--stage",
        "3",
        "--steps",
        "2",
        "--output-dir",
        str(out),
        *COMMON,
    ]
    proc = subprocess.run(cmd, env=env, cwd=ROOT, capture_output=True, text=True, timeout=240)
    assert proc.returncode == 0, proc.stderr[-3000:]
    state = json.loads((out / "stage3" / "final" / "trainer_state.json").read_text())
    assert state["world_size"] == 2 and state["step"] == 2
    TriRelVLAPolicy.from_pretrained(out / "stage3" / "final")


@pytest.mark.slow
def test_data_parallel_under_accelerate_launch(demo_file, tmp_path):
    out = tmp_path / "acc"
    env = {**os.environ, "PYTHONPATH": str(ROOT), "OMP_NUM_THREADS": "1", "HF_HUB_OFFLINE": "1"}
    accelerate = Path(sys.executable).with_name("accelerate")
    cmd = [str(accelerate), "launch", "--multi_gpu", "--num_processes", "2", "--num_machines", "1",
           "--mixed_precision", "no", "--dynamo_backend", "no", "--main_process_port", "29534",
           "-m", "trirelvla_agent.train.cli", "--data", demo_file, "--stage", "1", "--steps", "2",
           "--output-dir", str(out), *COMMON]  # fmt: skip
    proc = subprocess.run(cmd, env=env, cwd=ROOT, capture_output=True, text=True, timeout=240)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert json.loads((out / "stage1" / "final" / "trainer_state.json").read_text())["world_size"] == 2
