"""The name an upload is loaded under (web.uploads.upload_name)."""

import pytest

from web.uploads import MAX_STEM_CHARS, upload_name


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
