"""loadtest.target: loopback only, unless asked; the CLI refuses before sending anything."""

from __future__ import annotations

import pytest

from cli import main
from loadtest import RemoteTargetError, Target, is_loopback


@pytest.mark.parametrize("host", ["127.0.0.1", "127.9.8.7", "localhost", "LOCALHOST", "::1",
                                  "[::1]"])  # fmt: skip
def test_loopback_hosts(host):
    assert is_loopback(host)


@pytest.mark.parametrize("host", ["example.com", "10.0.0.1", "0.0.0.0", "192.0.2.1", "::",
                                  "localhost.example.com", "127.0.0.1.nip.io"])  # fmt: skip
def test_other_hosts_are_remote(host):
    assert not is_loopback(host)


def test_parse_defaults_the_path_and_derives_the_rest_base():
    target = Target.parse("ws://127.0.0.1:8000")
    assert (target.ws_url, target.http_base) == ("ws://127.0.0.1:8000/ws", "http://127.0.0.1:8000")
    assert Target.parse("http://localhost:81/").ws_url == "ws://localhost:81/ws"
    assert Target.parse("ws://[::1]:9/socket").ws_url == "ws://[::1]:9/socket"


def test_remote_refused_unless_allowed():
    with pytest.raises(RemoteTargetError, match="not this machine"):
        Target.parse("ws://192.0.2.1:8000/ws")
    assert Target.parse("ws://192.0.2.1:8000/ws", allow_remote=True).host == "192.0.2.1"
    with pytest.raises(ValueError, match="expected ws://"):
        Target.parse("ftp://127.0.0.1/")


def test_cli_refuses_a_remote_url(capsys):
    assert main(["loadtest", "--url", "ws://192.0.2.1:8000", "--duration", "1"]) == 2
    assert "not this machine" in capsys.readouterr().err
