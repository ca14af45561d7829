"""tissue.propagation: the multi-source breadth-first search (docs/design.md §1)."""

import numpy as np
import pytest

from tissue import InvalidArgumentError, box_lattice, lattice_node, top_centre_node
from tissue.propagation import PropagationSearch, half_space_count, propagate

#: Large enough to act as a half-space for depth 15 from the top-centre node.
HALF_SPACE = (33, 17, 33)

#: Pinned counts for 18 and 26 neighbours (docs/design.md §1: 3,971 and 4,851 at n = 10). The
# 26-count
#: is the half cube (2n+1)²(n+1) (Chebyshev distance); the 18-count has no such simple form.
COUNTS_18 = [1, 14, 59, 156, 325, 586, 959, 1464, 2121, 2950, 3971, 5204, 6669, 8386, 10375, 12656]
COUNTS_26 = [(2 * n + 1) ** 2 * (n + 1) for n in range(16)]


@pytest.fixture(scope="module", params=[6, 18, 26])
def half_space(request):
    return request.param, box_lattice(HALF_SPACE, neighbours=request.param)


def test_half_space_counts(half_space):
    neighbours, model = half_space
    search = PropagationSearch(model)
    top = top_centre_node(HALF_SPACE)
    counts = [search.search(np.array([top]), np.array([n])).node_count for n in range(16)]
    expected = {
        6: [half_space_count(n) for n in range(16)],
        18: COUNTS_18,
        26: COUNTS_26,
    }[neighbours]
    assert counts == expected


def test_half_space_formula_values():
    assert [half_space_count(n) for n in (1, 2, 5, 10)] == [6, 19, 146, 891]


def test_queue_is_by_depth_and_visits_each_node_once():
    model = box_lattice(HALF_SPACE, neighbours=6)
    queue = propagate(model, top_centre_node(HALF_SPACE), 10)
    assert np.unique(queue.order).size == queue.order.size == 891
    assert np.all(np.diff(queue.node_depth) >= 0)
    assert queue.order[0] == top_centre_node(HALF_SPACE)
    assert queue.layer_start.tolist()[:4] == [0, 1, 6, 19]
    # A node's depth is its axis (Manhattan) distance from the contact on this lattice.
    grid = np.rint(model.node_rest_position / 0.004).astype(int)
    distance = np.abs(grid[queue.order] - grid[queue.order[0]]).sum(axis=1)
    np.testing.assert_array_equal(distance, queue.node_depth)


def test_two_overlapping_regions_merge_into_one_with_smallest_depths():
    model = box_lattice((30, 15, 30), neighbours=6)
    a = lattice_node((30, 15, 30), 10, 14, 15)
    b = lattice_node((30, 15, 30), 14, 14, 15)
    queue = propagate(model, [a, b], 3)
    assert queue.region_count == 1
    assert np.unique(queue.order).size == queue.order.size
    grid = np.rint(model.node_rest_position / 0.004).astype(int)
    to_a = np.abs(grid[queue.order] - grid[a]).sum(axis=1)
    to_b = np.abs(grid[queue.order] - grid[b]).sum(axis=1)
    np.testing.assert_array_equal(queue.node_depth, np.minimum(to_a, to_b))
    # Both contacts head the queue; then every region's layer 1 before any layer 2.
    assert set(queue.order[:2].tolist()) == {a, b}
    assert np.all(np.diff(queue.node_depth) >= 0)
    single = propagate(model, a, 3).node_count
    assert queue.node_count < 2 * single  # the overlap is counted once


def test_distant_regions_stay_separate_and_share_the_queue_by_layer():
    model = box_lattice((30, 15, 30), neighbours=6)
    a = lattice_node((30, 15, 30), 3, 14, 3)
    b = lattice_node((30, 15, 30), 26, 14, 26)
    queue = propagate(model, [a, b], 2)
    assert queue.region_count == 2
    assert queue.region_sizes().tolist() == [half_space_count(2)] * 2
    labels_by_layer = [
        set(queue.region_label[s:e])
        for s, e in zip(queue.layer_start[:-1], queue.layer_start[1:], strict=True)
    ]
    assert all(labels == {0, 1} for labels in labels_by_layer)


def test_contacts_with_different_depths_reach_each_their_own():
    model = box_lattice(HALF_SPACE, neighbours=6)
    a = lattice_node(HALF_SPACE, 8, 16, 16)
    b = lattice_node(HALF_SPACE, 24, 16, 16)
    queue = propagate(model, [a, b], [2, 5])
    assert queue.region_count == 2
    assert sorted(queue.region_sizes().tolist()) == [half_space_count(2), half_space_count(5)]


def test_fixed_nodes_are_never_entered():
    model = box_lattice((9, 4, 9), neighbours=6)
    queue = propagate(model, top_centre_node((9, 4, 9)), 10)
    assert not np.any(model.node_fixed[queue.order])


def test_depth_zero_is_the_contact_alone():
    model = box_lattice((9, 4, 9), neighbours=18)
    assert propagate(model, top_centre_node((9, 4, 9)), 0).order.tolist() == [
        top_centre_node((9, 4, 9))
    ]


@pytest.mark.parametrize(
    ("nodes", "depth", "argument"), [([10**6], 3, "contact_node"), ([5], -1, "depth")]
)
def test_bad_search_arguments(nodes, depth, argument):
    model = box_lattice((5, 5, 5), neighbours=6)
    with pytest.raises(InvalidArgumentError) as error:
        propagate(model, nodes, depth)
    assert error.value.argument == argument
