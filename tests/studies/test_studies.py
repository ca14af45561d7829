"""studies: the registry and ``softroom study NAME --quick`` writing its JSON and chart."""

import json

import pytest

from cli import main
from studies import run_study, study_names


def test_every_issue_study_is_registered():
    assert study_names() == [
        "accuracy", "fem", "stability", "calibration", "paper", "indentation", "continuum",
        "depth",
    ]  # fmt: skip
    with pytest.raises(ValueError, match="accuracy"):
        run_study("nope", "x")


def test_cli_quick_calibration_writes_json_and_chart(tmp_path, capsys):
    assert main(["study", "calibration", "--quick", "--out", str(tmp_path)]) == 0
    document = json.loads((tmp_path / "calibration.json").read_text())
    assert document["study"] == "calibration" and document["quick"] is True
    assert set(document["policies"]) == {"isotropic", "transversely_isotropic", "viscoelastic"}
    for policy in document["policies"].values():
        assert len(policy["forces_n"]) == len(policy["depths"])
    runs = document["drag"]["runs"]
    assert runs["adaptive"]["mean_active_nodes"] < document["drag"]["full_active_nodes"]
    # The whole-body switch makes the tight policy the full body at its peak: no error there.
    switched = runs["adaptive tight, whole-body switch"]
    assert switched["hold_rel_l2"] < 1e-6 < runs["adaptive tight"]["hold_rel_l2"]
    assert (tmp_path / "calibration.png").stat().st_size > 1000
    assert "calibration" in capsys.readouterr().err
