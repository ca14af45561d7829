import meshio
from organ_meshes import cube_tetra

from cli import main


def test_models_lists_every_phantom(capsys):
    assert main(["models"]) == 0
    out = capsys.readouterr().out
    for name, kind in (("paper-box", "solid"), ("liver", "solid"), ("stomach", "hollow")):
        assert any(line.split()[:2] == [name, kind] for line in out.splitlines())


def test_mesh_check_reports_what_it_built(tmp_path, capsys):
    position, tetra = cube_tetra(2, h=0.01)
    path = tmp_path / "cube.vtu"
    meshio.write(path, meshio.Mesh(position, [("tetra", tetra)]))
    assert main(["mesh", "check", str(path)]) == 0
    out = capsys.readouterr().out
    assert "solid organ" in out and "units              m" in out
    # Attached by its bottom face, as a room would build it; face springs on its inner faces.
    assert "nodes              27 (9 fixed)" in out and "across faces)" in out
    assert "stable step" in out and "ms" in out.split("stable step")[1].splitlines()[0]
    assert main(["mesh", "check", str(path), "--fixed", "none"]) == 0
    assert "nodes              27 (0 fixed)" in capsys.readouterr().out


def test_mesh_check_bad_file_is_one_line_and_nonzero(tmp_path, capsys):
    path = tmp_path / "broken.msh"
    path.write_text("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n3\n1 0 0\n")
    assert main(["mesh", "check", str(path)]) == 2
    captured = capsys.readouterr()
    assert "Traceback" not in captured.err and len(captured.err.strip().splitlines()) == 1
    assert captured.err.startswith("softroom mesh check: broken.msh")
