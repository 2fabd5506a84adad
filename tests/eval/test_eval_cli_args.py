"""csot-eval's command line: options from EvalConfig's fields, defaults in --help, one-line user errors."""

from __future__ import annotations

import dataclasses
import os

import pytest

from csot_bench.eval.cli import build_parser, config_from_args, main
from csot_bench.eval.config import HARNESS_FIELDS, EvalConfig


def _error(capsys) -> str:
    """The single line a user error prints on stderr."""
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1, lines
    return lines[0]


def _config(argv: list[str]) -> EvalConfig:
    return config_from_args(build_parser().parse_args(argv))


def test_defaults_are_evalconfig_defaults():
    assert _config(["--agent", "random"]) == EvalConfig(agent="random", out=os.path.join("eval_out", "random"))


def test_every_option_reaches_the_config():
    cfg = _config(
        [
            *("--agent", "random", "--checkpoint", "ckpt", "--agent-arg", "obs_mode=rgb", "--agent-arg", "x=1"),
            *("--suite", "task", "--split", "test", "--episodes", "5", "--seed", "3", "--shard", "1/4"),
            *("--image-size", "64", "--cameras", "wrist", "--num-envs", "2", "--video", "--video-episodes", "1"),
            *("--out", "runs/r", "--no-progress"),
        ]
    )
    want = EvalConfig(
        agent="random",
        checkpoint="ckpt",
        agent_kwargs={"obs_mode": "rgb", "x": "1"},  # text, as before: the factory converts
        suite="task",
        split="test",
        episodes=5,
        seed=3,
        shard=(1, 4),
        image_size=64,
        cameras=("wrist",),
        num_envs=2,
        video=True,
        video_episodes=1,
        out="runs/r",
        progress=False,
    )
    assert cfg == want


def test_every_evalconfig_field_is_an_option_or_filled_by_the_harness(capsys):
    with pytest.raises(SystemExit) as info:
        main(["--help"])
    assert info.value.code == 0
    text = capsys.readouterr().out
    for f in dataclasses.fields(EvalConfig):
        if f.name in HARNESS_FIELDS:
            assert "--" + f.name.replace("_", "-") not in text
        elif f.name == "agent_kwargs":
            assert "--agent-arg KEY=VALUE" in text
        else:
            assert "--" + f.name.replace("_", "-") in text, f.name
    for default in (
        "(default: all)",
        "(default: 128)",
        "(default: agentview wrist)",
        "(default: 0/1)",
        "(default: eval_out/AGENT)",
        "(default: --progress)",
        "(default: --no-video)",
    ):
        assert default in " ".join(text.split()), default
    assert "merge" in text and "--list-agents" in text and "--no-plots" in text and "--submit FILE" in text


def test_merge_is_a_subcommand_with_its_own_help(capsys):
    with pytest.raises(SystemExit) as info:
        main(["merge", "--help"])
    assert info.value.code == 0
    text = capsys.readouterr().out
    assert text.startswith("usage: csot-eval merge") and "--out OUT" in text and "DIR" in text


@pytest.mark.parametrize(
    "argv, message",
    [
        ([], "csot-eval: --agent is required (see --list-agents)"),
        (["--agent", "nope"], "csot-eval: unknown agent 'nope'; known agents: "),
        (["--agent", "random", "--suite", "kitchen"], "csot-eval: argument --suite: invalid choice: 'kitchen'"),
        (["--agent", "random", "--split", "val"], "csot-eval: argument --split: invalid choice: 'val'"),
        (["--agent", "random", "--shard", "4/4"], "csot-eval: shard '4/4' needs 0 <= i < n"),
        (["--agent", "random", "--shard", "half"], "csot-eval: shard must be 'i/n' with integers, got 'half'"),
        (["--agent", "random", "--episodes", "0"], "csot-eval: episodes must be a positive int or None, got 0"),
        (["--agent", "random", "--episodes", "x"], "csot-eval: argument --episodes: invalid int value: 'x'"),
        (["--agent", "random", "--cameras", "top"], "csot-eval: argument --cameras: invalid choice: 'top'"),
        (["--agent", "random", "--agent-arg", "rgb"], "csot-eval: --agent-arg takes KEY=VALUE, got 'rgb'"),
        (["--agent", "random", "--no-such-flag"], "csot-eval: unrecognized arguments: --no-such-flag"),
        (["evaluate"], "csot-eval: argument COMMAND: invalid choice: 'evaluate' (choose from 'merge', 'carry')"),
        (["merge"], "csot-eval merge: the following arguments are required: DIR, --out"),
    ],
)
def test_user_errors_are_one_line_with_exit_2(argv, message, tmp_path, capsys):
    if "--agent" in argv:
        argv = [*argv, "--out", str(tmp_path / "run"), "--no-progress"]
    assert main(argv) == 2
    assert _error(capsys).startswith(message)
    assert not os.path.exists(tmp_path / "run")  # rejected before anything is written


def test_merge_of_missing_directories(tmp_path, capsys):
    missing = str(tmp_path / "nothing")
    assert main(["merge", missing, "--out", str(tmp_path / "m")]) == 2
    assert _error(capsys) == f"csot-eval merge: {missing} is not an evaluation directory (no config.json)"


def test_out_that_is_a_file(tmp_path, capsys):
    path = tmp_path / "file"
    path.write_text("")
    assert main(["--agent", "random", "--suite", "task", "--episodes", "1", "--out", str(path), "--no-progress"]) == 2
    assert (
        _error(capsys) == f"csot-eval: --out {str(path)!r} is a file; it must be a directory (new, or a run to resume)"
    )


def test_resume_with_other_options_names_the_difference(tmp_path, capsys):
    out = str(tmp_path / "run")
    args = ["--agent", "random", "--suite", "task", "--split", "train", "--episodes", "1", "--no-progress"]
    assert main([*args, "--out", out, "--no-plots"]) == 0
    capsys.readouterr()
    assert main([*args, "--out", out, "--seed", "1", "--no-plots"]) == 2
    line = _error(capsys)
    assert line.startswith(f"csot-eval: {out} holds a run with another configuration") and "seed: 0" in line
