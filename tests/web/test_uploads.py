"""web.uploads: the name an upload is loaded under, and a bad file's clear error."""

import pytest

from organs.settings import MeshLimits
from web.uploads import MAX_STEM_CHARS, UploadError, _without_paths, load_upload, upload_name


@pytest.mark.parametrize(
    ("filename", "suffix", "expected"),
    [
        ("liver.msh", ".msh", "liver.msh"),
        ("Liver.OBJ", ".OBJ", "Liver.obj"),
        ("../../etc/passwd.vtk", ".vtk", "passwd.vtk"),  # no path from the client is kept
        ("C:\\cases\\my liver (1).stl", ".stl", "my_liver_1.stl"),
        (".obj", ".obj", "upload.obj"),
        ("...msh", ".msh", "upload.msh"),
    ],
)
def test_the_users_file_name_is_kept_safe(filename, suffix, expected):
    assert upload_name(filename, suffix) == expected


def test_a_long_name_is_cut():
    name = upload_name("x" * 500 + ".msh", ".msh")
    assert name == "x" * MAX_STEM_CHARS + ".msh"


def test_a_loaders_message_loses_the_servers_temporary_folder():
    path = "/tmp/softroom-upload-abc123/liver.stl"
    message = f"liver.stl: cannot open {path} (see /tmp/softroom-upload-abc123)"
    cleaned = _without_paths(message, path)
    assert "softroom-upload" not in cleaned and "/tmp" not in cleaned
    assert cleaned.startswith("liver.stl: cannot open liver.stl")


async def test_garbage_and_absurd_meshes_get_a_clear_422():
    limits = MeshLimits(max_coordinate_m=10.0)
    kwargs = {"units": None, "build": "auto", "timeout_s": 60.0, "memory_bytes": 2 << 30,
              "limits": limits}  # fmt: skip
    garbage = bytes(range(256)) * 8  # not UTF-8, no STL structure
    with pytest.raises(UploadError) as refused:
        await load_upload(garbage, "scan.stl", **kwargs)
    assert refused.value.status == 422 and "scan.stl" in refused.value.message
    assert "No module" not in refused.value.message
    absurd = b"v 0 0 0\nv 1e30 0 0\nv 0 1e30 0\nv 0 0 1e30\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"
    with pytest.raises(UploadError) as refused:
        await load_upload(absurd, "absurd.obj", **{**kwargs, "units": "m"})
    assert refused.value.status == 422 and "1e+30 m across" in refused.value.message
    assert "softroom-upload" not in refused.value.message
