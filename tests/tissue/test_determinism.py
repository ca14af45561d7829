"""Simulation.advance_ticks is deterministic: the same script gives the same state hash at
every tick, however the ticks are grouped into calls, on every stepping path."""

import subprocess
import sys

import pytest
from scripted import GROUPINGS, PATHS, scripted_run


@pytest.fixture(scope="module")
def runs():
    """Per path and grouping, the scripted run (computed once for the module)."""
    cache = {}

    def get(path, grouping):
        if (path, grouping) not in cache:
            cache[path, grouping] = scripted_run(path, GROUPINGS[grouping])
        return cache[path, grouping]

    return get


@pytest.mark.parametrize("path", sorted(PATHS))
@pytest.mark.parametrize("grouping", ["four", "irregular"])
def test_the_grouping_of_ticks_changes_no_bit(runs, path, grouping):
    one, grouped = runs(path, "one"), runs(path, grouping)
    assert len(grouped.hashes) < len(one.hashes)  # batches of several ticks were run
    for tick, digest in grouped.hashes.items():
        assert digest == one.hashes[tick], f"{path}, {grouping}: tick {tick} differs"


@pytest.mark.parametrize("path", sorted(PATHS))
def test_the_same_script_twice_gives_the_same_hashes(runs, path):
    again = scripted_run(path, GROUPINGS["irregular"])
    assert again.hashes == runs(path, "irregular").hashes
    assert len(set(again.hashes.values())) > len(again.hashes) // 2  # the state moves


def test_each_path_runs_what_it_names(runs):
    from tissue import box_lattice

    free = int((~box_lattice((12, 6, 12)).node_fixed).sum())
    assert runs("banded", "four").most_active == free  # the whole body, banded
    assert runs("region", "four").most_active < free
    assert runs("guard", "four").rejected > 0 and runs("guard", "four").fell_back
    assert runs("pressure", "four").rejected == 0
    assert len(runs("adaptive_depth", "four").depths) > 1  # depths re-chosen on the way
    region = runs("region", "four")
    assert region.sim.active_node_count < region.most_active  # settled nodes were let go


def test_the_hash_is_the_same_in_a_fresh_process(runs):
    code = (
        "from scripted import scripted_run, GROUPINGS\n"
        "print(scripted_run('region', GROUPINGS['four']).hashes[80])\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        check=True,
        cwd=__file__.rsplit("/", 1)[0],
    )
    assert result.stdout.strip() == runs("region", "four").hashes[80]
