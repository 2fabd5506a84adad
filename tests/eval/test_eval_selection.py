"""`--episodes N` spreads a quick run over each list (every len/N-th episode), so it sees every task."""

from csot_bench.eval.selection import stride_indices


def test_stride_indices_spread_over_the_list():
    assert stride_indices(70, 3) == [0, 23, 46]
    assert stride_indices(20, None) == stride_indices(20, 20) == stride_indices(20, 50) == list(range(20))
    assert stride_indices(105, 1) == [0]
    for length, n in ((105, 7), (100, 2), (100, 13), (97, 96)):
        picked = stride_indices(length, n)
        assert len(picked) == len(set(picked)) == n and picked == sorted(picked) and picked[-1] < length


def test_a_quick_run_sees_every_task_of_a_list_sorted_by_task():
    tasks = [t for t in range(7) for _ in range(15)]  # 7 tasks, 15 episodes each, in task order
    assert {tasks[i] for i in stride_indices(len(tasks), 7)} == set(range(7))
    assert stride_indices(len(tasks), 7) == stride_indices(len(tasks), 7)  # deterministic
