"""studies.accuracy on a small box: error falls with depth and levels off; the table's schema."""

import io

import numpy as np

from studies.accuracy import (
    MEASURES,
    chart_depth,
    chart_error_map,
    chart_pareto,
    depth_for_error,
    study_body,
)
from studies.common import Progress
from tissue import box_lattice, top_centre_node

SHAPE = (12, 6, 12)


def small_result():
    model = box_lattice(SHAPE)
    progress = Progress(100, "test", stream=io.StringIO())
    return study_body(
        "small",
        model,
        top_centre_node(SHAPE),
        (1, 2, 3, 4, 6, 8, 10),
        (1e-3,),
        repeats=1,
        progress=progress,
    )


def test_error_falls_with_depth_and_levels_off(tmp_path):
    model = box_lattice(SHAPE)
    body = small_result()
    rows = body["cases"][0]["depths"]
    for measure in MEASURES:
        values = np.array([r[measure] for r in rows])
        assert np.all(np.diff(values) <= 1e-6), measure
        assert values[0] > 5 * values[-1], measure
    largest = np.array([r["max_nodal"] for r in rows])
    drops = -np.diff(largest)
    assert drops[-1] < 0.2 * drops[0]  # levels off: the last layer adds little
    # The field's L2 error is far above the old zone RMS: the far field is where depth-n errs.
    assert rows[0]["rel_l2"] > 3 * rows[0]["zone_rms"]
    nodes = [r["nodes"] for r in rows]
    assert nodes == sorted(nodes) and nodes[-1] <= body["free_nodes"]
    # The study's JSON pieces and the charts.
    assert set(body["timing"]) == {"propagation", "ordered", "full"}
    assert all(t["cost_per_simulated_s"] > 0 for t in body["timing"]["propagation"])
    document = {"bodies": [body]}
    chart_pareto(document, tmp_path / "a.png")
    chart_depth(document, tmp_path / "b.png")
    chart_error_map(model, top_centre_node(SHAPE), body, tmp_path / "c.png", depths=(1, 4))
    assert (tmp_path / "a.png").stat().st_size > 1000
    assert (tmp_path / "c.png").stat().st_size > 1000


def test_depth_for_error_reads_the_first_depth_under_each_level():
    rows = [
        {"depth": 1, "rel_l2": 0.2, "tip": 0.3},
        {"depth": 2, "rel_l2": 0.04, "tip": 0.08},
        {"depth": 3, "rel_l2": 0.005, "tip": 0.02},
    ]
    found = depth_for_error(rows, ("rel_l2", "tip"))
    assert found["rel_l2<=0.05"] == 2 and found["rel_l2<=0.01"] == 3
    assert found["tip<=0.05"] == 3 and found["tip<=0.01"] is None


def test_each_depth_says_whether_its_static_solve_converged():
    body = small_result()
    case = body["cases"][0]
    assert case["reference_converged"] is True
    assert all(r["converged"] is True and r["residual_n"] <= 1e-9 for r in case["depths"])
