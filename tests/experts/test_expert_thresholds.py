"""Expert success over fixed seeds (Meta-World's policy tests do the same, with a 0.8 bar).

The bar is 90% on every cell (suite, split, level) over its tasks, and 80% on every task of a cell: the full check
(20 seeds per task, every suite, split and level) is the slow test; the default run checks 5 seeds per task on two
splits.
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
    """Every cell at 90% or more over its tasks, and no task of a cell below 80%: a task may fall between the two
    (push, whose target may have to go around the reference and can roll or slide off a leg; place-in on the far
    Object placements)."""
    rates = {}
    for task in get_suite(suite).tasks(split, level):
        rate, failed = expert_success(suite, split, level, task, range(20))
        rates[task] = rate
        assert rate >= 0.8, f"{task} on {suite}/{split}/L{level}: {rate:.0%}, failed seeds {failed}"
    cell = sum(rates.values()) / len(rates)
    assert cell >= 0.9, f"{suite}/{split}/L{level}: {cell:.1%} over its tasks {rates}"


def test_evaluate_cli_selects_tasks(capsys):
    from csot_bench.experts.evaluate import main

    assert main(["--suites", "task", "--splits", "train", "--tasks", "reach", "--seeds", "1"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 2 and " reach " in lines[0] and "over 1 " in lines[1]
    with pytest.raises(SystemExit):
        main(["--tasks", "no-such-task", "--seeds", "1"])
    assert "no-such-task" in capsys.readouterr().err
