"""studies.depth_budget: one point per room setting, the whole-body switch as what it is."""

import io

import pytest

from studies.common import Progress
from studies.depth_budget import budget_comparison, chart_cost_error, study_body
from tissue import box_lattice, top_centre_node
from tissue.lifecycle import WHOLE_BODY_FRACTION

SHAPE = (8, 5, 8)


@pytest.fixture(scope="module")
def body():
    model = box_lattice(SHAPE)
    progress = Progress(2, "t", stream=io.StringIO())
    return study_body("box", model, top_centre_node(SHAPE), (0.25e-3, 1e-3), progress)


def _points(body, kind, switch):
    return {p["label"]: p for p in body["points"] if p["kind"] == kind
            and p["whole_body_switch"] == switch}  # fmt: skip


def test_the_switch_makes_every_region_past_its_fraction_the_whole_body(body):
    free = body["free_nodes"]
    off, on = _points(body, "fixed", None), _points(body, "fixed", WHOLE_BODY_FRACTION)
    assert off.keys() == on.keys()
    for label, bare in off.items():
        if bare["mean_nodes"] >= WHOLE_BODY_FRACTION * free:
            assert on[label]["mean_nodes"] == free and on[label]["worst_rel_l2"] == 0.0
        else:
            assert on[label] == {**bare, "whole_body_switch": WHOLE_BODY_FRACTION}
    errors = [p["worst_rel_l2"] for p in off.values()]
    assert errors == sorted(errors, reverse=True) and errors[-1] < 1e-6


def test_a_budget_on_each_forces_field_earns_no_nodes_over_the_fixed_depth(body):
    # The finding of docs/decisions/adaptive-depth.md, on a small box: the same depth at every
    # force, so the same nodes as the fixed depth that meets the budget.
    for row in body["budgets"]:
        assert row["policy_error"] <= row["budget"] and row["fixed_error"] <= row["budget"]
        if row["measure"] == "worst_rel_l2":
            assert row["policy_nodes"] == row["fixed_nodes"]
    largest = [r for r in body["budgets"] if r["measure"] == "worst_rel_l2_of_largest"]
    assert any(r["policy_nodes"] < r["fixed_nodes"] for r in largest)


def test_the_comparison_takes_the_cheapest_fixed_depth_within_the_budget(body):
    fixed = _points(body, "fixed", None).values()
    for row in budget_comparison(body["points"]):
        within = [p["mean_nodes"] for p in fixed if p[row["measure"]] <= row["budget"]]
        assert row["fixed_nodes"] == min(within)


def test_the_chart_is_drawn(body, tmp_path):
    chart_cost_error({"bodies": [body]}, tmp_path / "depth.png")
    assert (tmp_path / "depth.png").stat().st_size > 1000
