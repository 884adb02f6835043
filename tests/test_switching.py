"""The switching dispatch (issue 18, item 3): which rows of a branch are switch points and
by which switch, on synthetic rows (the switches themselves are tested end to end in
tests/test_branch_switch.py, tests/test_period_doubling.py and tests/test_atlas.py)."""

from __future__ import annotations

from types import SimpleNamespace

import pytest

from slipcop_ocp import cycle as cyc
from slipcop_ocp.branches import BranchResult
from slipcop_ocp.period_doubling import NotOffered
from slipcop_ocp.switching import follow_switch, switch_points

ROWS = [  # (special, kind, status)
    ("end", "range", "target"),
    ("branch_point", "crossing", "located"),
    ("period_doubling", "-1", "located"),
    ("branch_point", "+1", "located"),
    ("fold", "turn", "located"),
    ("period_doubling", "-1", "switch"),  # where the branch was switched onto
    ("neimark_sacker", "complex", "located"),
]


def _branch(cycle):
    rows = [{"special": s, "kind": k, "status": st, "parameter_value": 0.3 + 0.01 * i}
            for i, (s, k, st) in enumerate(ROWS)]
    problem = SimpleNamespace(solver=SimpleNamespace(cycle=cycle))
    return BranchResult(parameter="apex.speed", start=None, config=None, rows=rows,
                        problem=problem)


@pytest.mark.parametrize("cycle, expected", [
    (cyc.half_step(), [(1, "switched"), (2, "period2"), (3, "asymmetric")]),
    (cyc.steps(1), [(1, "switched"), (2, "period2")]),
    (cyc.steps(2), [(1, "switched"), (2, "period2")]),
], ids=["half-step", "full-step", "stride"])
def test_switch_points_by_kind_and_cycle(cycle, expected):
    """A +1 branch point is an asymmetric switch on a symmetric half step only; the row a
    branch was switched onto at, a fold, a Neimark-Sacker point and an end are none."""
    assert switch_points(_branch(cycle)) == expected


@pytest.mark.parametrize("index, name", [(4, "switched"), (5, "period2"), (1, "period2"),
                                         (3, "switched")],
                         ids=["fold", "switch-row", "crossing-as-period2",
                              "plus-one-as-switched"])
def test_a_row_that_is_no_such_switch_point_is_refused(index, name):
    with pytest.raises(NotOffered, match=f"row {index} .* is not a {name} switch point"):
        follow_switch(_branch(cyc.half_step()), index, name)


def test_an_unknown_switch_is_an_error():
    with pytest.raises(ValueError, match="unknown switch 'pd'"):
        follow_switch(_branch(cyc.half_step()), 2, "pd")
