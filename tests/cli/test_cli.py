"""cli: the parser built from the tools' entry points; a server-only install; one-line errors."""

import subprocess
import sys
from importlib import metadata

import pytest

from cli import build_parser, discover, main
from organs.commands import register as register_mesh
from web.commands import register as register_serve

SERVER_ONLY = {"mesh": register_mesh, "serve": register_serve}


def test_the_dev_install_registers_every_tool():
    assert set(discover()) == {"bench", "loadtest", "mesh", "serve", "study"}
    help_text = build_parser().format_help()
    for command in ("serve", "bench", "loadtest", "study", "mesh", "models", "demo"):
        assert command in help_text
    assert "not installed" not in help_text


def test_a_server_only_install_lacks_the_tools_and_says_how_to_add_them(capsys):
    help_text = build_parser(SERVER_ONLY).format_help()
    assert "{models,mesh,serve}" in help_text
    assert "not installed: bench, loadtest, study; they come with softroom-tools" in help_text
    assert main(["bench", "engine"], tools=SERVER_ONLY) == 2
    err = capsys.readouterr().err
    assert err.startswith("softroom bench: not installed;") and len(err.splitlines()) == 1


def test_bench_capacity_from_loadtest_joins_the_bench_group():
    parser = build_parser()
    args = parser.parse_args(["bench", "capacity", "--quick", "--out", "x"])
    assert args.quick and args.out == "x" and args.run.__module__ == "loadtest.command"
    assert parser.parse_args(["bench", "engine"]).run.__module__ == "bench.commands"


def test_an_unknown_command_is_a_usage_error_not_a_traceback(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["nope"])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert "invalid choice: 'nope'" in err and "Traceback" not in err


def test_python_dash_m_cli_is_the_softroom_script():
    result = subprocess.run(
        [sys.executable, "-m", "cli", "serve", "--port", "not-a-port"],
        capture_output=True, text=True, check=False,
    )  # fmt: skip
    assert result.returncode == 2
    assert "invalid int value: 'not-a-port'" in result.stderr
    assert "Traceback" not in result.stderr


def test_a_tool_whose_module_is_gone_is_absent_but_a_broken_one_raises(monkeypatch, tmp_path):
    from importlib.metadata import EntryPoint

    import cli.tools

    gone = EntryPoint("bench", "no_such_tool.commands:register", cli.ENTRY_POINT_GROUP)
    monkeypatch.setattr(cli.tools, "entry_points", lambda group: [gone])
    assert discover() == {}
    (tmp_path / "broken_tool.py").write_text("import no_such_dependency\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    broken = EntryPoint("bench", "broken_tool:register", cli.ENTRY_POINT_GROUP)
    monkeypatch.setattr(cli.tools, "entry_points", lambda group: [broken])
    with pytest.raises(ModuleNotFoundError):
        discover()


def test_version_prints_the_installed_version(capsys):
    with pytest.raises(SystemExit) as done:
        main(["--version"])
    assert done.value.code == 0
    assert capsys.readouterr().out.strip() == f"softroom {metadata.version('softroom')}"
