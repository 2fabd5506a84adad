"""csot-leaderboard's command line: documented options, one-line user errors (exit 2) apart from rejections (1)."""

from __future__ import annotations

import pytest

from csot_bench.leaderboard.cli import main


def _error(capsys) -> str:
    """The single line a user error prints on stderr."""
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1, lines
    return lines[0]


def test_help_documents_the_subcommands_and_options(capsys):
    for argv, expected in (
        ([], ("validate", "render")),
        (["validate"], ("FILE files or directories",)),
        (["render"], ("--dir DIR leaderboard directory (default: the repository's leaderboards/)",)),
    ):
        with pytest.raises(SystemExit) as info:
            main([*argv, "--help"])
        assert info.value.code == 0
        text = " ".join(capsys.readouterr().out.split())
        assert text.startswith(" ".join(["usage: csot-leaderboard", *argv]))
        for part in expected:
            assert part in text


def test_user_errors(tmp_path, capsys):
    missing = str(tmp_path / "missing.json")
    assert main(["validate", missing]) == 2
    assert _error(capsys) == f"csot-leaderboard validate: no such file or directory: {missing}"
    assert main(["validate", str(tmp_path)]) == 2
    assert _error(capsys) == f"csot-leaderboard validate: no *.json file in {tmp_path}"
    assert main(["render", "--dir", missing]) == 2
    assert _error(capsys) == f"csot-leaderboard render: --dir {missing!r} is not a directory"
    assert main([]) == 2
    assert _error(capsys).startswith("csot-leaderboard: the following arguments are required: COMMAND")
    assert main(["publish"]) == 2
    assert _error(capsys).startswith("csot-leaderboard: argument COMMAND: invalid choice: 'publish'")


def test_unreadable_file_is_a_rejection(tmp_path, capsys):
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    assert main(["validate", str(bad)]) == 1
    assert _error(capsys).startswith(f"rejected: {bad}: ")
