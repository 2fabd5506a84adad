"""The dataset commands' command lines (csot-data, csot-replay): defaults in --help, one-line user errors."""

from __future__ import annotations

import dataclasses

import pytest

from csot_bench.data.cli import main as data_main
from csot_bench.data.replay import main as replay_main


def _error(capsys) -> str:
    """The single line a user error prints on stderr."""
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1, lines
    return lines[0]


def _help(main, argv: list[str], capsys) -> str:
    with pytest.raises(SystemExit) as info:
        main([*argv, "--help"])
    assert info.value.code == 0
    return " ".join(capsys.readouterr().out.split())


@pytest.fixture
def junk(tmp_path) -> str:
    path = tmp_path / "junk.hdf5"
    path.write_bytes(b"not an HDF5 file" * 64)
    return str(path)


def test_help_shows_defaults_and_documents_every_option(capsys):
    text = _help(data_main, [], capsys)
    assert text.startswith("usage: csot-data") and "info" in text and "show" in text
    text = _help(data_main, ["info"], capsys)
    assert "PATH dataset file" in text and "--verify read every frame" in text
    text = _help(data_main, ["show"], capsys)
    assert "--frames FRAMES frames in a PNG strip (default: 8)" in text and "--demo DEMO demo index" in text
    text = _help(replay_main, [], capsys)
    assert "(default: 1e-09)" in text and "--demos N [N ...] demo indices" in text and "path dataset file" in text


@pytest.mark.parametrize("command", [["info"], ["show", "--demo", "0"]])
def test_missing_and_unreadable_files(command, junk, tmp_path, capsys):
    name = command[0]
    missing = str(tmp_path / "missing.hdf5")
    assert data_main([*command[:1], missing, *command[1:]]) == 2
    assert _error(capsys) == f"csot-data {name}: {missing}: no such file"
    assert data_main([*command[:1], junk, *command[1:]]) == 2
    assert _error(capsys).startswith(f"csot-data {name}: {junk}: cannot be opened as HDF5, corrupt or not an HDF5")
    assert data_main([*command[:1], str(tmp_path), *command[1:]]) == 2
    assert _error(capsys) == f"csot-data {name}: {tmp_path}: is a directory, not a dataset file"


def test_data_usage_errors(small_dataset, capsys):
    path, _ = small_dataset
    assert data_main([]) == 2
    assert _error(capsys) == "csot-data: the following arguments are required: COMMAND (see csot-data --help)"
    assert data_main(["stats", path]) == 2
    assert _error(capsys).startswith(
        "csot-data: argument COMMAND: invalid choice: 'stats' (choose from 'info', 'show')"
    )
    assert data_main(["show", path]) == 2
    assert _error(capsys).startswith("csot-data show: the following arguments are required: --demo")
    assert data_main(["show", path, "--demo", "9"]) == 2
    assert _error(capsys) == f"csot-data show: {path} has 9 demos (indices 0 to 8); --demo 9 is out of range"
    assert data_main(["show", path, "--demo", "1", "--frames", "0"]) == 2
    assert _error(capsys) == "csot-data show: --frames must be >= 1, got 0"


def test_replay_user_errors(small_dataset, junk, tmp_path, capsys):
    path, _ = small_dataset
    missing = str(tmp_path / "missing.hdf5")
    assert replay_main([missing]) == 2
    assert _error(capsys) == f"csot-replay: {missing}: no such file"
    assert replay_main([junk]) == 2
    assert _error(capsys).startswith(f"csot-replay: {junk}: cannot be opened as HDF5")
    assert replay_main([path, "--demos", "1", "12"]) == 2
    assert _error(capsys) == f"csot-replay: {path} has 9 demos (indices 0 to 8); --demos [12] is out of range"
    assert replay_main([path, "--atol", "tight"]) == 2
    assert _error(capsys).startswith("csot-replay: argument --atol: invalid float value: 'tight'")
    assert replay_main([]) == 2
    assert _error(capsys) == "csot-replay: the following arguments are required: path (see csot-replay --help)"


def test_generate_help_shows_every_option_with_its_default(capsys):
    from csot_bench.data.generate import main as generate_main
    from csot_bench.data.generate_config import GenerateConfig

    text = _help(generate_main, [], capsys)
    for f in dataclasses.fields(GenerateConfig):
        if f.name != "collector":  # hidden: tests inject a fake one
            assert "--" + f.name.replace("_", "-") in text, f.name
    for default in ("(default: 1)", "(default: 2)", "(default: 128)", "(default: agentview wrist)", "(default: 3.0)"):
        assert default in text, default
    assert "(default: --no-depth)" in text and "--suite {" in text and "--level {1,2,3}" in text
    assert "--collector" not in text


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--suite", "kitchen"], "csot-generate: argument --suite: invalid choice: 'kitchen' (choose from "),
        (["--split", "val"], "csot-generate: argument --split: invalid choice: 'val' (choose from 'train', 'test')"),
        (["--level", "4"], "csot-generate: argument --level: invalid choice: 4 (choose from 1, 2, 3)"),
        (["--episodes-per-task", "0"], "csot-generate: episodes_per_task must be >= 1, got 0"),
        (["--max-attempts-factor", "0.5"], "csot-generate: max_attempts_factor must be >= 1, got 0.5"),
        (["--tasks", "juggle"], "csot-generate: tasks ['juggle'] are not in scene/train/level 2: "),
    ],
)
def test_generate_user_errors(extra, message, tmp_path, capsys):
    from csot_bench.data.generate import main as generate_main

    out = str(tmp_path / "d.hdf5")
    argv = ["--suite", "scene", "--split", "train", "--episodes-per-task", "1", "--out", out, "--workers", "0"]
    assert generate_main([*argv, *extra]) == 2
    assert _error(capsys).startswith(message)
    assert list(tmp_path.iterdir()) == []  # rejected before anything is written


def test_generate_refuses_an_unreadable_existing_out(junk, tmp_path, capsys):
    from csot_bench.data.generate import main as generate_main

    argv = ["--suite", "scene", "--split", "train", "--episodes-per-task", "1", "--workers", "0"]
    assert generate_main(argv) == 2
    assert _error(capsys) == "csot-generate: the following arguments are required: --out (see csot-generate --help)"
    assert generate_main([*argv, "--out", junk]) == 2
    assert _error(capsys).startswith(f"csot-generate: {junk} exists and is not a readable dataset: cannot be opened")
