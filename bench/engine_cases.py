"""The engine bench's cases: the BFS counts, the paper's Fig. 6 and the full-body step.

See bench.engine for what each case measures and the JSON it gives.
"""

from __future__ import annotations

import time

import numpy as np

from bench.timing import median_time, shape_name

PAPER_SHAPE = (30, 15, 30)
LARGE_SHAPE = (100, 50, 100)
FIG6_DEPTHS = tuple(range(1, 21))
QUICK_DEPTHS = (1, 5, 10)
BFS_DEPTHS = tuple(range(16))
BFS_SHAPE = (33, 17, 33)  # the top-centre node is 16 nodes from every side: a half-space to 15
PULL_M = 0.01  # the drag target: 1 cm above the grabbed node's rest position


# --- BFS counts ----------------------------------------------------------------------------------


def bfs_counts() -> dict:
    """{"6": [...], "18": [...], "26": [...]}: nodes within depth 0..15 of a half-space surface
    node (the top-centre node of BFS_SHAPE), and the 6-neighbour formula for comparison."""
    import tissue
    from tissue.propagation import PropagationSearch, half_space_count

    node = tissue.top_centre_node(BFS_SHAPE)
    counts: dict = {"lattice": list(BFS_SHAPE), "depths": list(BFS_DEPTHS)}
    for neighbours in (6, 18, 26):
        model = tissue.box_lattice(BFS_SHAPE, neighbours=neighbours)
        search = PropagationSearch(model)
        queue = search.search(np.array([node]), np.array([BFS_DEPTHS[-1]]))
        counts[str(neighbours)] = [int(queue.layer_start[n + 1]) for n in BFS_DEPTHS]
    counts["formula_6"] = [half_space_count(n) for n in BFS_DEPTHS]
    return counts


# --- Fig. 6 --------------------------------------------------------------------------------------


def _drag_target(model, node: int) -> np.ndarray:
    return model.node_rest_position[node] + np.array([0.0, PULL_M, 0.0])


def fig6_cases(neighbours: int, depths, repeats: int) -> list[dict]:
    """init, queue and region cases on the paper's lattice for each depth."""
    import tissue
    from tissue.propagation import PropagationSearch

    model = tissue.box_lattice(PAPER_SHAPE, neighbours=neighbours)
    node = tissue.top_centre_node(PAPER_SHAPE)
    target = _drag_target(model, node)
    search = PropagationSearch(model)
    cases = []
    for depth in depths:
        cases += _fig6_depth(model, search, node, target, depth, repeats)
    return cases


def _fig6_depth(model, search, node: int, target, depth: int, repeats: int) -> list[dict]:
    """The init, queue and region cases of one depth (see fig6_cases)."""
    from tissue.simulation import Simulation

    neighbours = model.metadata["neighbours"]
    base = {"lattice": list(PAPER_SHAPE), "neighbours": neighbours}
    label = f"{shape_name(PAPER_SHAPE)} n{neighbours}"

    def init():
        sim = Simulation(model, depth=depth, whole_body_fraction=None)
        sim.add_drag(node, target)
        return sim

    init_s, init_first = median_time(init, repeats)
    contact, contact_depth = np.array([node]), np.array([depth])
    queue_s, queue_first = median_time(lambda: search.search(contact, contact_depth), 5 * repeats)
    nodes = search.search(contact, contact_depth).node_count

    sim = Simulation(model, depth=depth, guard=False, whole_body_fraction=None)
    sim.add_drag(node, target)
    dt = sim.max_dt
    steps = max(20, 200_000 // max(nodes, 1))
    start = time.perf_counter()
    sim.run_steps(1, dt)
    region_first = time.perf_counter() - start
    batch_s, _ = median_time(lambda: sim.run_steps(steps, dt), repeats)

    ordered = Simulation(model, depth=depth, guard=False, ordered=True, whole_body_fraction=None)
    ordered.add_drag(node, target)
    ordered_dt = ordered.max_dt
    ordered.run_steps(1, ordered_dt)
    ordered_s, _ = median_time(lambda: ordered.run_steps(steps, ordered_dt), repeats)

    guarded = Simulation(model, depth=depth, whole_body_fraction=None)
    guarded.add_drag(node, target)
    call_s, call_first = median_time(lambda: guarded.step(dt), 10 * repeats, warmup=5)

    common = {**base, "depth": depth, "nodes": nodes}
    return [
        {
            "name": f"init {label} depth {depth}",
            "kind": "init",
            **common,
            "median_s": init_s,
            "first_call_s": init_first,
        },
        {
            "name": f"queue {label} depth {depth}",
            "kind": "queue",
            **common,
            "median_s": queue_s,
            "first_call_s": queue_first,
        },
        {
            "name": f"region {label} depth {depth}",
            "kind": "region",
            **common,
            "median_s": batch_s / steps,
            "steps_per_call": steps,
            "update": "unordered (engine default)",
            "dt_s": dt,
            "per_simulated_ms_s": batch_s / steps * 1e-3 / dt,
            "ordered_median_s": ordered_s / steps,
            "ordered_dt_s": ordered_dt,
            "ordered_per_simulated_ms_s": ordered_s / steps * 1e-3 / ordered_dt,
            "step_call_s": call_s,
            "first_call_s": region_first,
            "step_call_first_s": call_first,
            "active_nodes": sim.active_node_count,
        },
    ]


# --- full body -----------------------------------------------------------------------------------


def jacobi_step(kernel, nodes, pair, M, C, dt) -> None:
    """One step of a per-node kernel (tissue.jacobi) from ``pair[0]`` into ``pair[1]``, then
    the pair swapped for the next."""
    kernel(
        nodes,
        pair[0].node_position,
        pair[0].node_velocity,
        pair[0].spring_relaxation_force,
        pair[1].node_position,
        pair[1].node_velocity,
        M,
        C,
        dt,
    )
    pair.reverse()


def perturbed_states(model, seed: int = 0):
    """Two states off rest (so no spring is trivially at its rest length), ping-pong buffers."""
    from tissue.model import State

    rng = np.random.default_rng(seed)
    state = State.at_rest(model)
    free = model.free_nodes
    spacing = float(np.min(model.spring_rest_length))
    state.node_position[free] += rng.normal(0.0, 0.01 * spacing, (free.size, 3))
    return state, state.copy()


def full_case(shape, neighbours: int, repeats: int, baseline_repeats: int) -> dict:
    """The full-body symplectic step: engine (public call, bare kernels) and numpy baseline."""
    import tissue
    from bench.baseline import NumpyMassSpring
    from tissue import integrators, parallelism
    from tissue.bands import spring_bands
    from tissue.stability import stable_time_step

    model = tissue.box_lattice(shape, neighbours=neighbours)
    dt = stable_time_step(model)
    a, b = perturbed_states(model)
    pair = [a, b]

    def api():
        integrators.symplectic_euler(model, pair[0], pair[1], None, dt)
        pair.reverse()

    api_s, api_first = median_time(api, repeats, warmup=3)
    kernels = _bare_kernel_medians(model, pair, dt, repeats)
    free = model.free_nodes
    banded = spring_bands(model).complete
    stepper = NumpyMassSpring(model)
    position, velocity = a.node_position.copy(), a.node_velocity.copy()
    baseline_s, _ = median_time(lambda: stepper.step(position, velocity, dt), baseline_repeats)
    return {
        "name": f"full {shape_name(shape)} n{neighbours} symplectic",
        "kind": "full",
        "lattice": list(shape),
        "neighbours": neighbours,
        "depth": None,
        "nodes": model.node_count,
        "free_nodes": int(free.size),
        "springs": model.spring_count,
        "median_s": api_s,
        "first_call_s": api_first,
        "kernel_used": "banded"
        if banded
        else ("parallel" if parallelism.use_parallel(free.size) else "springs-once"),
        "parallel_used": not banded and bool(parallelism.use_parallel(free.size)),
        **kernels,
        "baseline_median_s": baseline_s,
        "speedup_vs_baseline": baseline_s / api_s,
        "dt_s": dt,
    }


def _bare_kernel_medians(model, pair: list, dt: float, repeats: int) -> dict:
    """full_case's medians of the bare kernels: Jacobi serial and parallel, springs-once."""
    from tissue import integrators
    from tissue.forces import kernel_model, no_contacts
    from tissue.jacobi import JACOBI_KERNELS

    M = kernel_model(model)
    C = no_contacts(model.node_count)
    free = model.free_nodes
    kernels = {}
    for parallel in (False, True):
        kernel = JACOBI_KERNELS[("symplectic_euler", False, parallel)]

        def raw(kernel=kernel):
            jacobi_step(kernel, free, pair, M, C, dt)

        kernels[parallel] = median_time(raw, repeats, warmup=3)[0]

    force, share = integrators._whole_body_arrays(model)

    def springs_once():
        integrators._whole_body_symplectic(
            free,
            pair[0].node_position,
            pair[0].node_velocity,
            pair[1].node_position,
            pair[1].node_velocity,
            M,
            C,
            share,
            force,
            dt,
        )
        pair.reverse()

    return {
        "kernel_springs_once_s": median_time(springs_once, repeats, warmup=3)[0],
        "kernel_serial_s": kernels[False],
        "kernel_parallel_s": kernels[True],
    }
