"""bench.protocol and ``softroom bench protocol``: a smoke run that checks what it writes."""

from __future__ import annotations

import json
import shutil

import pytest

from cli import main


@pytest.mark.skipif(shutil.which("node") is None, reason="the JavaScript half needs node")
def test_bench_protocol_writes_both_codecs_figures(tmp_path):
    assert main(["bench", "protocol", "--out", str(tmp_path), "--quick"]) == 0
    result = json.loads((tmp_path / "protocol.json").read_text())
    assert result["workload"]["node_total"] == 13500 and result["workload"]["delta_nodes"] == 891
    for language in ("python", "javascript"):
        for frame in ("snapshot", "delta"):
            forms = result[language][frame]
            assert set(forms) == {"full", "quantised", "json"}
            assert forms["quantised"]["bytes"] < forms["full"]["bytes"] < forms["json"]["bytes"]
            assert all(form["encode_ms"] > 0 and form["decode_ms"] > 0 for form in forms.values())
    for frame in ("snapshot", "delta"):
        for form in ("full", "quantised"):  # one format: the same bytes from both codecs
            py, js = result["python"][frame][form], result["javascript"][frame][form]
            assert py["bytes"] == js["bytes"]
    assert result["targets"]["met"] and result["quantisation"]["within_bound"]
    assert not (tmp_path / "protocol-workload.bin").exists()
