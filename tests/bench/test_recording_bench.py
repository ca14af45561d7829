import json

from cli import main


def test_recording_reports_bytes_by_part_and_the_rate_ratio(tmp_path, capsys):
    out = tmp_path / "out"
    code = main(["bench", "recording", "--out", str(out), "--seconds", "1.5", "--pairs", "1",
                 "--trainees", "2"])  # fmt: skip
    assert code == 0
    document = json.loads((out / "recording.json").read_text())
    assert (document["trainees"], document["pairs"], document["organ"]) == (2, 1, "liver")
    sizes = document["bytes_per_hour"]
    assert {"inputs", "keyframes", "hashes", "total"} <= set(sizes)
    assert sizes["total"] == sizes["inputs"] + sizes["keyframes"] + sizes["hashes"]
    assert 0 < sizes["inputs"] < sizes["keyframes"]  # drags on the 1 µm grid: 4 bytes each
    assert sizes["hashes"] == 48 * 3600  # 48 bytes a mark, one a second
    assert len(document["keyframe_bytes"]) == 1  # the start's: a keyframe each 10 s
    # CPU shares are figures, not bounds: over a 1.5 s run they vary past 1.
    for share in document["cpu_share"].values():
        assert len(share["each"]) == 1 and share["median"] > 0
    rates = document["physics_rate"]
    assert len(rates["with"]) == len(rates["without"]) == 1
    assert document["ratio"]["each"] == [rates["with"][0] / rates["without"][0]]
    assert "MB/h" in capsys.readouterr().out
