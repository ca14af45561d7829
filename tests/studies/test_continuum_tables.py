"""studies.continuum_tables: continuum.json's rows as continuum.md's tables."""

from __future__ import annotations

import json

from studies.continuum_tables import main, markdown, summary_table


def row(poisson, depth, converged=True):
    return {
        "poisson_ratio": poisson, "depth": depth, "nodes": 1234, "converged": converged,
        "rel_l2": 0.1234, "energy": 0.2, "max_nodal": 0.05, "tip": 0.01234,
        "force_error": -0.0456, "volume_change": -1e-4,
    }  # fmt: skip


DOCUMENT = {
    "loads": [
        {
            "force_n": 0.25,
            "reference": "neo-hookean",
            "load_steps": 4,
            "lattice": "(E, nu)",
            "rows": [row(0.3, 5), row(0.3, None, converged=False), row(0.49, 5)],
        }
    ]
}


def test_the_summary_puts_each_nu_on_a_line_and_each_depth_in_a_column():
    lines = summary_table(DOCUMENT["loads"][0]).splitlines()
    assert lines[0] == "| ν | depth 5 | depth full |"  # noqa: RUF001
    assert lines[2] == "| 0.3 | 12.3 / 1.23 / -4.6 | 12.3 / 1.23 / -4.6 (unconverged) |"
    assert lines[3] == "| 0.49 | 12.3 / 1.23 / -4.6 | not run |"


def test_every_row_is_listed_under_its_load_s_title(tmp_path, capsys):
    text = markdown(DOCUMENT)
    assert text.startswith("**0.25 N against the neo-hookean reference, 4 load step(s); (E, nu)**")
    assert (
        "| 0.3 | full (1,234) | 12.3 % | 20.0 % | 5.0 % | 1.23 % | -4.6 % | -0.010 % | False |"
        in text
    )
    path = tmp_path / "continuum.json"
    path.write_text(json.dumps(DOCUMENT))
    assert main([str(path)]) == 0
    assert capsys.readouterr().out == text
    assert main([]) == 2
