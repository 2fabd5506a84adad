"""Expert success over fixed seeds (Meta-World's policy tests do the same, with a 0.8 bar).

The bar is 90% on both the train and the test split of every suite: the full check (20 seeds per task,
every suite, split and level) is the slow test; the default run checks 5 seeds per task on two splits.
"""

import pytest

from csot_bench.experts.evaluate import expert_success
from csot_bench.suites import get_suite
from csot_bench.tasks import TASKS


@pytest.mark.parametrize("task", list(TASKS))
@pytest.mark.parametrize("suite,split,level", [("scene", "train", 1), ("compound", "test", 2)])
def test_expert_succeeds_on_fixed_seeds(suite, split, level, task):
    if task not in get_suite(suite).tasks(split, level):
        pytest.skip(f"{task} is not in {suite}/{split}/L{level}")
    rate, failed = expert_success(suite, split, level, task, range(5))
    assert rate >= 0.8, f"{task} on {suite}/{split}/L{level}: failed seeds {failed}"


@pytest.mark.slow
@pytest.mark.parametrize("suite", ["scene", "object", "task", "compound"])
@pytest.mark.parametrize("split,level", [("train", 1), ("test", 1), ("test", 2), ("test", 3)])
def test_expert_reaches_90_percent_everywhere(suite, split, level):
    for task in get_suite(suite).tasks(split, level):
        rate, failed = expert_success(suite, split, level, task, range(20))
        assert rate >= 0.9, f"{task} on {suite}/{split}/L{level}: {rate:.0%}, failed seeds {failed}"


def test_evaluate_cli_selects_tasks(capsys):
    from csot_bench.experts.evaluate import main

    assert main(["--suites", "task", "--splits", "train", "--tasks", "reach", "--seeds", "1"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 2 and " reach " in lines[0] and "over 1 " in lines[1]
    with pytest.raises(SystemExit):
        main(["--tasks", "no-such-task", "--seeds", "1"])
    assert "no-such-task" in capsys.readouterr().err
