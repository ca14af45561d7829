"""Text for the command line: ``softroom models`` and ``softroom mesh check FILE`` (issue 3).

``mesh check`` loads a file exactly as a room would (:func:`organs.load_organ`) and reports what
it built, or the one-line error; it never shows a traceback, because users run it to find out
what is wrong with a mesh before they bring it to a room.
"""

from __future__ import annotations

import math
from pathlib import Path

from tissue.stability import stable_time_step

from .load import load_organ
from .organ import Organ
from .phantoms import PHANTOMS, phantom

#: Sizes, m, outside which a mesh is unlikely to be in the unit it was read in: no organ is
#: over 1 m across or under 5 mm.
PLAUSIBLE_SIZE = (0.005, 1.0)


def models_table() -> str:
    """The built-in phantoms: name, kind, nodes, springs (builds each once)."""
    rows = [("name", "kind", "nodes", "springs", "size (m)", "description")]
    for name, (info, _) in PHANTOMS.items():
        organ = phantom(name)
        size = "x".join(f"{v:.3f}" for v in organ.summary()["size_m"])
        rows.append(
            (
                name,
                info.kind,
                str(organ.model.node_count),
                str(organ.model.spring_count),
                size,
                info.description,
            )
        )
    widths = [max(len(row[c]) for row in rows) for c in range(len(rows[0]))]
    return "\n".join(
        "  ".join(cell.ljust(width) for cell, width in zip(row, widths, strict=True)).rstrip()
        for row in rows
    )


def organ_report(organ: Organ) -> str:
    """A short multi-line account of what was built."""
    s = organ.summary()
    (lx, ly, lz), (hx, hy, hz) = s["bounds_m"]
    lines = [
        f"{s['source']}: {s['kind']} organ",
        f"  nodes              {s['nodes']} ({s['fixed_nodes']} fixed)",
        f"  springs            {s['springs']}"
        + (f" ({s['bending_springs']} bending)" if s["bending_springs"] is not None else "")
        + (f" ({s['face_springs']} across faces)" if s["face_springs"] else ""),
        f"  surface triangles  {s['surface_triangles']} over {s['render_vertices']} vertices",
    ]
    if s["tetrahedra"] is not None:
        lines.append(f"  tetrahedra         {s['tetrahedra']}")
    if s["closed"] is not None:
        closed = "closed" if s["closed"] else "open (no volume term)"
        lines.append(f"  shell              {closed}")
        if s["closed"]:
            lines.append(
                "  hint: built as a hollow wall around contents; if this is the surface of a "
                "solid organ (a liver, a kidney), pass --solid to fill it (bench/recovery.py: "
                "SOFA's liver.obj stayed dented after 18 of 20 pulls hollow, 4 of 20 solid)"
            )
    lines += [
        f"  units              {s['units']}" + (f" ({s['units_source']})") + ", model in m",
        f"  bounds (m)         [{lx:.4g}, {ly:.4g}, {lz:.4g}] .. [{hx:.4g}, {hy:.4g}, {hz:.4g}]",
        f"  mass               {s['mass_kg']:.4g} kg"
        + (
            f" (+{100 * s['added_mass_kg'] / (s['mass_kg'] - s['added_mass_kg']):.2g} % on "
            f"{s['mass_scaled_nodes']} nodes of degenerate elements, for the stable step)"
            if s["mass_scaled_nodes"]
            else ""
        ),
    ]
    step = stable_time_step(organ.model)
    lines.append(
        f"  stable step        {step * 1e3:.3g} ms"
        + (f" ({math.ceil(1e-3 / step)} substeps per 1 ms tick)" if 0 < step < 1e-3 else "")
    )
    extent = max(s["size_m"])
    low, high = PLAUSIBLE_SIZE
    if not low <= extent <= high:
        lines.append(
            f"  hint: the mesh is {extent:.3g} m across, unlike an organ; if the file is not "
            "in metres, pass --units cm or --units mm"
        )
    return "\n".join(lines)


def check_mesh_file(
    path: str | Path, units: str | None = None, build: str = "auto", fixed: str = "bottom"
):
    """Load ``path`` as a room would. Returns (exit code, text): 0 and the report, or 2 and
    one line naming the problem."""
    try:
        organ = load_organ(path, units=units, build=build, fixed=fixed)
    except (ValueError, OSError) as error:  # every organs/tissue error is a ValueError
        name = Path(path).name
        return 2, str(error) if str(error).startswith(name) else f"{name}: {error}"
    except Exception as error:  # a mesh library's own failure: still one line, never a trace
        return 2, f"{Path(path).name}: cannot load the mesh: {type(error).__name__}: {error}"
    return 0, organ_report(organ)
