"""The adversarial audit of the success predicates: every case's predicate agrees with what the instruction says."""

import pytest

from csot_bench.audit import tasks as audit
from csot_bench.tasks import TASKS


@pytest.mark.parametrize("task", list(TASKS))
def test_every_audit_case_agrees(task):
    selected = [c for c in audit.cases() if c.task == task]
    assert any(c.expected for c in selected) and any(not c.expected for c in selected)
    wrong = [(r.name, r.expected, r.reported) for r in audit.run_cases(selected) if not r.ok]
    assert not wrong, f"{task}: (case, expected, reported) {wrong}"


def test_audit_cli_prints_each_case_and_exits_zero(capsys):
    assert audit.main(["--tasks", "reach"]) == 0
    out = capsys.readouterr().out
    assert "touching the target after pushing it 4 cm" in out and "cases agree" in out
