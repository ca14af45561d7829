"""Reading mesh files into plain arrays (issue 3): points, tetrahedra, triangles, units.

Libraries: meshio for volume formats (Gmsh ``.msh`` 2.2/4.1, VTK unstructured grids ``.vtk``,
``.vtu``, Medit ``.mesh``, Abaqus ``.inp``), trimesh for surfaces (``.obj``, ``.stl``, ``.ply``,
``.off``). Two legacy formats that real organ meshes still use and meshio cannot read are parsed
here: Gmsh's format 1 (``$NOD``/``$ELM``, the SOFA liver) and VTK legacy ``POLYDATA``
(ASCII or big-endian BINARY points and polygons).

Units: a file carries none in general. Coordinates are scaled to metres by the ``units``
argument ("m", "cm", "mm"); when it is None the file's header comments are read for a statement
such as "This file uses centimeters as units", else the unit is guessed from the mesh's size: the
one that makes its largest bounding-box side nearest an organ's (ORGAN_EXTENT_M, 5–30 cm), so a
file in millimetres is not read as a 150 m organ (issue 16). The argument and the header are
authoritative; a guess says so in ``units_source``.

Nothing here builds a model; :mod:`organs.load` checks the arrays and builds.
"""

from __future__ import annotations

import contextlib
import io
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import MeshFileError
from .settings import ORGAN_EXTENT_M

#: Metres per unit.
UNIT_SCALE = {"m": 1.0, "cm": 0.01, "mm": 0.001}
#: ``units_source`` when the unit was guessed from the mesh's size (module docstring).
GUESSED = "guessed from its size"

SURFACE_SUFFIXES = (".obj", ".stl", ".ply", ".off")
VOLUME_SUFFIXES = (".msh", ".vtk", ".vtu", ".mesh", ".inp")
SUPPORTED_SUFFIXES = SURFACE_SUFFIXES + VOLUME_SUFFIXES

# meshio cell types folded into ours; anything else that has volume is refused, not dropped.
_IGNORED_CELLS = {"vertex", "line", "line3"}
_UNIT_WORDS = (
    (re.compile(r"\b(millimet(er|re)s?|mm)\b", re.I), "mm"),
    (re.compile(r"\b(centimet(er|re)s?|cm)\b", re.I), "cm"),
    (re.compile(r"\b(met(er|re)s?)\b", re.I), "m"),
)


@dataclass(frozen=True, eq=False)
class MeshData:
    """A mesh as read, before any check.

    Attributes:
        node_position: (N, 3) float64, m (already scaled by the units).
        tetra: (E, 4) int64 node indices, or None for a surface file.
        triangles: (T, 3) int64 node indices, or None when the file has tetrahedra only.
        units: the file's unit, "m", "cm" or "mm".
        units_source: how the unit was decided: "argument", "file header" or GUESSED.
        source: the file name.
    """

    node_position: np.ndarray
    tetra: np.ndarray | None
    triangles: np.ndarray | None
    units: str
    units_source: str
    source: str


def check_units(units: str | None) -> str | None:
    """Return ``units`` if None or a known unit, else raise MeshFileError."""
    if units is not None and units not in UNIT_SCALE:
        raise MeshFileError(f"units: expected one of {sorted(UNIT_SCALE)}, got {units!r}")
    return units


def read_mesh(path: str | Path, units: str | None = None) -> MeshData:
    """Read a mesh file (see the module docstring for formats and units).

    Raises:
        MeshFileError: a missing or unreadable file, an unsupported format, corrupt contents, or
            no tetrahedra or triangles in it. The message names the file.
    """
    check_units(units)
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in SUPPORTED_SUFFIXES:
        raise MeshFileError(
            f"{path.name}: unsupported mesh format {suffix or '(no suffix)'!r}; "
            f"supported: {', '.join(SUPPORTED_SUFFIXES)}"
        )
    try:
        raw = path.read_bytes()
    except OSError as error:
        raise MeshFileError(f"{path.name}: cannot read the file: {error.strerror}") from None
    if not raw.strip():
        raise MeshFileError(f"{path.name}: the file is empty")
    head = raw[:4096].decode("latin-1")
    if suffix in SURFACE_SUFFIXES:
        points, tetra, triangles = _read_surface(path, suffix)
    elif suffix == ".msh" and head.lstrip().startswith("$NOD"):
        points, tetra, triangles = _read_gmsh1(path, raw.decode("latin-1"))
    elif suffix == ".vtk" and re.search(r"^DATASET\s+POLYDATA", head, re.M):
        points, tetra, triangles = _read_vtk_polydata(path, raw)
    else:
        points, tetra, triangles = _read_meshio(path)
    if tetra is None and triangles is None:
        raise MeshFileError(f"{path.name}: the file has no tetrahedra and no triangles")
    if units is not None:
        unit, unit_source = units, "argument"
    else:
        found = _units_from_header(head, suffix)
        unit, unit_source = (found, "file header") if found else (guess_units(points), GUESSED)
    return MeshData(
        node_position=np.ascontiguousarray(points, dtype=np.float64) * UNIT_SCALE[unit],
        tetra=tetra,
        triangles=triangles,
        units=unit,
        units_source=unit_source,
        source=path.name,
    )


def guess_units(points: np.ndarray) -> str:
    """The unit that puts the largest bounding-box side of ``points`` (file units) nearest
    ORGAN_EXTENT_M on a log scale; metres on a tie, or when nothing is finite."""
    finite = np.asarray(points, dtype=np.float64)
    finite = finite[np.all(np.isfinite(finite), axis=1)] if finite.ndim == 2 else finite[:0]
    extent = float(np.ptp(finite, axis=0).max()) if len(finite) else 0.0
    if not extent > 0.0:
        return "m"
    low, high = ORGAN_EXTENT_M

    def distance(unit: str) -> float:
        size = extent * UNIT_SCALE[unit]
        return max(np.log10(low / size), np.log10(size / high), 0.0)

    return min(UNIT_SCALE, key=distance)  # dicts keep order: "m" first wins a tie


def _units_from_header(head: str, suffix: str) -> str | None:
    """The unit named in the file's leading comment lines, or None.

    Only comment lines are read ('#' for OBJ/PLY/OFF/VTK headers, '//' and '$Comments' are not
    standard), so a coordinate or a name that happens to contain "m" never sets the unit.
    """
    comments = []
    for line in head.splitlines()[:20]:
        text = line.strip()
        if text.startswith("#"):
            comments.append(text.lstrip("#"))
        elif suffix == ".vtk" and len(comments) < 2 and text and not text[0].isdigit():
            # VTK legacy: line 2 is a free-text title, the conventional place for a note.
            comments.append(text)
    for text in comments:
        for pattern, unit in _UNIT_WORDS:
            if pattern.search(text) and re.search(r"\bunits?\b", text, re.I):
                return unit
    return None


def _read_surface(path: Path, suffix: str):
    import trimesh

    try:
        # process=False keeps the file's vertex order, so error messages name the file's indices
        # and NaN vertices are reported rather than silently dropped.
        mesh = trimesh.load(str(path), file_type=suffix[1:], process=False, force="mesh")
    except Exception as error:  # trimesh raises many types for corrupt files
        raise MeshFileError(f"{path.name}: not a readable {suffix} surface: {error}") from None
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise MeshFileError(f"{path.name}: no triangles found in the {suffix} file")
    points = np.asarray(mesh.vertices, dtype=np.float64)
    faces = np.asarray(mesh.faces, dtype=np.int64)
    if suffix == ".stl":
        points, faces = _weld_stl(path, points, faces)
    return points, None, faces


def _weld_stl(path: Path, points: np.ndarray, faces: np.ndarray):
    """STL stores every triangle's corners separately: weld exactly coincident corners.

    Only bit-identical coordinates are merged (no tolerance), so two distinct nodes of a user's
    mesh are never fused; a NaN corner is reported, not merged.
    """
    bad = np.flatnonzero(~np.all(np.isfinite(points), axis=1))
    if bad.size:
        raise MeshFileError(
            f"{path.name}: triangle {int(bad[0]) // 3} has a non-finite corner "
            f"{points[bad[0]].tolist()}"
        )
    unique, inverse = np.unique(points, axis=0, return_inverse=True)
    return unique, inverse.reshape(-1)[faces]


def _read_meshio(path: Path):
    import meshio

    sink = io.StringIO()
    try:
        # meshio prints its own complaints before raising; a CLI must print one line only.
        with contextlib.redirect_stdout(sink), contextlib.redirect_stderr(sink):
            mesh = meshio.read(str(path))
    except (Exception, SystemExit) as error:  # meshio raises many types, and even exits
        printed = " ".join(sink.getvalue().split()).removeprefix("Error: ")
        detail = str(error).strip() if not isinstance(error, SystemExit) else printed
        detail = (detail or printed or type(error).__name__).splitlines()[0]
        raise MeshFileError(f"{path.name}: not a readable mesh file: {detail}") from None
    tetra, triangles, quads = [], [], []
    for block in mesh.cells:
        if block.type == "tetra":
            tetra.append(block.data)
        elif block.type == "triangle":
            triangles.append(block.data)
        elif block.type == "quad":
            quads.append(block.data)
        elif block.type not in _IGNORED_CELLS:
            raise MeshFileError(
                f"{path.name}: unsupported element type {block.type!r} ({len(block.data)} of "
                "them); softroom builds from tetrahedra or triangles"
            )
    for quad in quads:  # a quad splits into two triangles along its 0–2 diagonal
        triangles.append(np.concatenate([quad[:, [0, 1, 2]], quad[:, [0, 2, 3]]]))
    points = np.asarray(mesh.points, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] not in (2, 3):
        raise MeshFileError(f"{path.name}: points have shape {points.shape}, expected (N, 3)")
    if points.shape[1] == 2:
        points = np.column_stack([points, np.zeros(len(points))])
    tet = np.concatenate(tetra).astype(np.int64) if tetra else None
    tri = np.concatenate(triangles).astype(np.int64) if triangles else None
    return points, tet, tri


def _read_gmsh1(path: Path, text: str):
    """Gmsh format 1: ``$NOD`` count, ``id x y z`` lines, ``$ENDNOD``, ``$ELM`` count,
    ``id type phys elem nnodes nodes...`` lines, ``$ENDELM``. Node ids map to 0-based rows."""
    lines = [line.strip() for line in text.splitlines()]
    try:
        nod = lines.index("$NOD")
        count = int(lines[nod + 1])
        node_rows = np.array([row.split() for row in lines[nod + 2 : nod + 2 + count]], float)
        if lines[nod + 2 + count] != "$ENDNOD" or node_rows.shape != (count, 4):
            raise ValueError("the $NOD block does not hold the number of nodes it declares")
        elm = lines.index("$ELM")
        element_count = int(lines[elm + 1])
        element_lines = lines[elm + 2 : elm + 2 + element_count]
        if len(element_lines) != element_count or lines[elm + 2 + element_count] != "$ENDELM":
            raise ValueError("the $ELM block does not hold the number of elements it declares")
    except (ValueError, IndexError) as error:
        raise MeshFileError(f"{path.name}: corrupt Gmsh format 1 file: {error}") from None
    node_ids = node_rows[:, 0].astype(np.int64)
    row_of = {int(node_id): row for row, node_id in enumerate(node_ids)}
    tetra, triangles = [], []
    for number, line in enumerate(element_lines):
        fields = line.split()
        try:
            kind, size = int(fields[1]), int(fields[4])
            ids = [int(value) for value in fields[5 : 5 + size]]
            if len(ids) != size:
                raise ValueError
            rows = [row_of[node_id] for node_id in ids]
        except (ValueError, IndexError):
            raise MeshFileError(f"{path.name}: element {number} is malformed: {line!r}") from None
        except KeyError as missing:
            raise MeshFileError(
                f"{path.name}: element {number} names node id {missing} not in $NOD"
            ) from None
        if kind == 4:
            tetra.append(rows)
        elif kind == 2:
            triangles.append(rows)
        elif kind not in (1, 15):  # lines and points carry no body
            raise MeshFileError(
                f"{path.name}: element {number} has unsupported Gmsh type {kind} "
                "(softroom builds from tetrahedra, type 4, or triangles, type 2)"
            )
    tet = np.array(tetra, dtype=np.int64) if tetra else None
    tri = np.array(triangles, dtype=np.int64) if triangles else None
    return node_rows[:, 1:], tet, tri


def _read_vtk_polydata(path: Path, raw: bytes):
    """VTK legacy POLYDATA: ``POINTS n type`` then ``POLYGONS n size`` (ASCII or BINARY).

    BINARY blocks are big-endian (the VTK legacy standard), read at exact byte offsets, so a file
    whose binary block was mangled (e.g. re-encoded as text) is detected, not misread.
    """
    header = raw[:1024].split(b"\n")
    if len(header) < 4:
        raise MeshFileError(f"{path.name}: truncated VTK header")
    binary = header[2].strip().upper() == b"BINARY"
    try:
        if binary:
            return _vtk_binary(raw)
        return _vtk_ascii(raw.decode("latin-1"))
    except (ValueError, IndexError) as error:
        raise MeshFileError(f"{path.name}: corrupt VTK POLYDATA file: {error}") from None


_VTK_TYPES = {"float": ">f4", "double": ">f8", "int": ">i4", "vtktypeint64": ">i8"}


def _vtk_binary(raw: bytes):
    match = re.search(rb"^POINTS\s+(\d+)\s+(\w+)\s*\n", raw, re.M)
    if match is None:
        raise ValueError("no POINTS section")
    count, kind = int(match.group(1)), match.group(2).decode().lower()
    if kind not in _VTK_TYPES:
        raise ValueError(f"unsupported POINTS type {kind!r}")
    dtype = np.dtype(_VTK_TYPES[kind])
    start = match.end()
    end = start + 3 * count * dtype.itemsize
    if end > len(raw):
        raise ValueError(f"POINTS declares {count} points but the file ends before them")
    points = np.frombuffer(raw[start:end], dtype=dtype).reshape(count, 3).astype(np.float64)
    rest = raw[end:].lstrip(b"\n\r ")
    polygons = re.match(rb"POLYGONS\s+(\d+)\s+(\d+)\s*\n", rest)
    if polygons is None:
        raise ValueError(
            f"POLYGONS section not found after the {count} binary points "
            "(the binary block is not the declared size)"
        )
    cells, size = int(polygons.group(1)), int(polygons.group(2))
    body = rest[polygons.end() : polygons.end() + 4 * size]
    if len(body) != 4 * size:
        raise ValueError(f"POLYGONS declares {size} integers but the file ends before them")
    return points, None, _vtk_polygons(np.frombuffer(body, dtype=">i4").astype(np.int64), cells)


def _vtk_ascii(text: str):
    tokens = text.split()
    at = tokens.index("POINTS")
    count = int(tokens[at + 1])
    points = np.array(tokens[at + 3 : at + 3 + 3 * count], dtype=np.float64).reshape(count, 3)
    at = tokens.index("POLYGONS")
    cells, size = int(tokens[at + 1]), int(tokens[at + 2])
    values = np.array(tokens[at + 3 : at + 3 + size], dtype=np.int64)
    if values.size != size:
        raise ValueError(f"POLYGONS declares {size} integers, found {values.size}")
    return points, None, _vtk_polygons(values, cells)


def _vtk_polygons(values: np.ndarray, cells: int) -> np.ndarray:
    """Legacy cell list ``n i0 .. i(n-1)`` repeated: triangles kept, polygons fanned."""
    triangles, at = [], 0
    for _ in range(cells):
        n = int(values[at])
        corners = values[at + 1 : at + 1 + n]
        if n < 3 or corners.size != n:
            raise ValueError(f"polygon at integer {at} has {n} corners")
        triangles.extend((corners[0], corners[k], corners[k + 1]) for k in range(1, n - 1))
        at += n + 1
    if at != values.size:
        raise ValueError(f"POLYGONS holds {values.size} integers but its cells use {at}")
    return np.array(triangles, dtype=np.int64).reshape(-1, 3)
