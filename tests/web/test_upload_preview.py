"""web.upload_preview: what the server makes of a mesh before a room is made (issue 20 item 1)."""

import dataclasses
import os

import httpx
import numpy as np
import pytest
import trimesh
from wsclient import Server

import web.upload_preview as upload_preview
from organs import load_organ

PREVIEW = "/api/rooms/upload/preview"
#: A closed tetrahedron's surface, outward, 150 units on a side (no unit in the file).
CORNERS = b"v 0 0 0\nv 150 0 0\nv 0 150 0\nv 0 0 150\n"
TETRA_SURFACE = CORNERS + b"f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"
#: The same tetrahedron as a volume: Gmsh 2.2, one element.
GMSH_TETRAHEDRON = (
    b"$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n4\n1 0 0 0\n2 150 0 0\n3 0 150 0\n"
    b"4 0 0 150\n$EndNodes\n$Elements\n1\n1 4 2 0 1 1 2 3 4\n$EndElements\n"
)


def _file(name: str, data: bytes) -> dict:
    return {"file": (name, data, "application/octet-stream")}


async def _preview(client: httpx.AsyncClient, name: str, data: bytes, **fields) -> dict:
    response = await client.post(PREVIEW, files=_file(name, data), data=fields)
    assert response.status_code == 200, response.text
    return response.json()


async def test_the_unit_guessed_from_the_size_is_said_and_can_be_overridden(server):
    response = await server.admin.post(PREVIEW, files=_file("mm.obj", TETRA_SURFACE))
    assert response.status_code == 200, response.text
    seen = response.json()
    assert (seen["units"], seen["units_source"]) == ("mm", "guessed from its size")
    assert seen["size_mm"] == [150.0, 150.0, 150.0]
    assert not any("unlike an organ" in hint for hint in seen["hints"]) and seen["file"] == "mm.obj"
    as_cm = await _preview(server.admin, "mm.obj", TETRA_SURFACE, units="cm")
    assert (as_cm["units"], as_cm["units_source"]) == ("cm", "argument")
    assert as_cm["size_mm"] == [1500.0, 1500.0, 1500.0]
    assert as_cm["mass_kg"] == pytest.approx(100 * seen["mass_kg"])  # a wall: 10² its area
    assert any("1500 mm across, unlike an organ" in hint for hint in as_cm["hints"])


async def test_a_unit_the_file_states_is_read_from_its_header(server):
    stated = b"# This file uses centimeters as units\n" + TETRA_SURFACE.replace(b"150", b"15")
    seen = await _preview(server.admin, "cm.obj", stated)
    assert (seen["units"], seen["units_source"], seen["size_mm"]) == (
        "cm", "file header", [150.0, 150.0, 150.0]
    )  # fmt: skip


async def test_solid_fills_a_closed_surface_and_hollow_says_it_could(server):
    solid = await _preview(server.admin, "t.obj", TETRA_SURFACE, build="solid")
    assert solid["kind"] == "solid" and solid["tetrahedra"] >= 1
    assert solid["changes"][0].startswith("the closed surface was filled with tetrahedra")
    assert solid["fixed"] == "bottom" and 0 < solid["fixed_nodes"] < solid["nodes"]
    hollow = await _preview(server.admin, "t.obj", TETRA_SURFACE, build="hollow", fixed="none")
    assert (hollow["kind"], hollow["closed"], hollow["tetrahedra"]) == ("hollow", True, None)
    assert hollow["fixed_nodes"] == 0 and hollow["changes"] == []
    auto = await _preview(server.admin, "t.obj", TETRA_SURFACE)
    assert auto["kind"] == "hollow" and "choose solid to fill it" in auto["hints"][0]
    volume = await _preview(server.admin, "t.msh", GMSH_TETRAHEDRON, build="hollow")
    assert volume["changes"] == ["the volume's boundary surface was taken as a hollow wall"]
    as_is = await _preview(server.admin, "t.msh", GMSH_TETRAHEDRON, build="solid")
    assert (as_is["kind"], as_is["tetrahedra"], as_is["changes"]) == ("solid", 1, [])


async def test_the_surface_sample_draws_the_organ_in_metres(server):
    seen = await _preview(server.admin, "t.obj", TETRA_SURFACE, build="hollow")
    surface = seen["surface"]
    assert len(surface["triangles"]) == 3 * seen["surface_triangles"]
    assert not surface["simplified"]
    assert max(surface["positions_m"]) == pytest.approx(0.15)
    assert sorted(set(surface["triangles"])) == list(range(len(surface["positions_m"]) // 3))


def test_a_large_surface_is_simplified_to_the_preview_limit(tmp_path, monkeypatch):
    path = tmp_path / "sphere.obj"
    trimesh.creation.icosphere(subdivisions=3, radius=50.0).export(path)  # 1280 triangles
    organ = load_organ(path, build="hollow", units="mm")
    monkeypatch.setattr(upload_preview, "MAX_PREVIEW_TRIANGLES", 300)
    surface = upload_preview.describe_upload(organ, "hollow", "bottom").surface
    assert surface.simplified and 100 < len(surface.triangles) // 3 <= 300
    position = np.reshape(surface.positions_m, (-1, 3))
    assert np.allclose(np.linalg.norm(position, axis=1), 0.05, rtol=0.05)  # still the sphere
    index = np.reshape(surface.triangles, (-1, 3))
    assert (index[:, 0] != index[:, 1]).all() and index.max() == len(position) - 1
    monkeypatch.setattr(upload_preview, "MAX_PREVIEW_TRIANGLES", 2)
    few = upload_preview.describe_upload(organ, "hollow", "bottom").surface
    assert few.simplified and 0 < len(few.triangles) <= 2 * 3


async def test_a_bad_file_is_refused_with_what_is_wrong_and_nothing_is_kept(server):
    broken = await server.admin.post(PREVIEW, files=_file("broken.obj", b"v 0 0 0\nf 1 2 3\n"))
    assert broken.status_code == 422
    assert broken.json()["detail"]["message"].startswith("broken.obj")
    no_suffix = await server.admin.post(PREVIEW, files=_file("noext", TETRA_SURFACE))
    assert no_suffix.status_code == 422 and "extension" in no_suffix.json()["detail"]["message"]
    as_m = await server.admin.post(PREVIEW, files=_file("mm.obj", TETRA_SURFACE),
                                   data={"units": "m"})  # fmt: skip
    assert as_m.status_code == 422 and "150 m across" in as_m.json()["detail"]["message"]
    open_solid = await server.admin.post(
        PREVIEW, files=_file("open.obj", CORNERS + b"f 1 3 2\n"), data={"build": "solid"}
    )
    assert open_solid.status_code == 422 and "open.obj" in open_solid.json()["detail"]["message"]
    bad_units = await server.admin.post(PREVIEW, files=_file("t.obj", TETRA_SURFACE),
                                        data={"units": "inch"})  # fmt: skip
    assert bad_units.status_code == 422
    assert (await server.admin.get("/api/rooms")).json() == []  # a preview makes no room
    bodies = os.path.join(server.settings.data_dir, "bodies")
    assert not os.path.exists(bodies) or os.listdir(bodies) == []


async def test_a_preview_needs_the_token_an_upload_needs(server):
    anonymous = await server.http.post(PREVIEW, files=_file("t.obj", TETRA_SURFACE))
    assert anonymous.status_code == 401
    wrong = await server.http.post(PREVIEW, files=_file("t.obj", TETRA_SURFACE),
                                   headers={"Authorization": "Bearer nope"})  # fmt: skip
    assert wrong.status_code == 401
    made = (await server.admin.post("/api/instructors", json={"name": "Alice"})).json()
    async with httpx.AsyncClient(
        base_url=server.base, headers={"Authorization": f"Bearer {made['token']}"}
    ) as alice:
        assert (await _preview(alice, "t.obj", TETRA_SURFACE))["kind"] == "hollow"
    room = await server.create_room()
    trainee = await server.invite(room["room"], "trainee", "Ana")
    bearer = {"Authorization": f"Bearer {trainee['token']}"}
    as_trainee = await server.http.post(PREVIEW, files=_file("t.obj", CORNERS), headers=bearer)
    assert as_trainee.status_code == 401  # an invitation is no principal


@pytest.fixture
async def small_uploads(settings):
    async with Server(dataclasses.replace(settings, max_upload_bytes=100)) as running:
        yield running


async def test_a_file_over_the_upload_limit_is_413(small_uploads):
    response = await small_uploads.admin.post(PREVIEW, files=_file("big.obj", TETRA_SURFACE * 3))
    assert response.status_code == 413
