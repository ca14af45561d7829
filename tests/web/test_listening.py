"""web.listening: the socket bound before the app starts, and the links' address."""

from __future__ import annotations

import socket
import subprocess
import sys

import pytest

from web.listening import PortInUseError, bind_listener, link_base, outward_address


def test_a_port_in_use_is_refused_with_how_to_choose_another():
    holder = bind_listener("127.0.0.1", 0)
    port = holder.getsockname()[1]
    try:
        with pytest.raises(PortInUseError, match=rf"port {port} .* --port N, or make run PORT=N"):
            bind_listener("127.0.0.1", port)
    finally:
        holder.close()


def test_serve_on_a_taken_port_exits_at_once_with_that_message(tmp_path):
    with socket.socket() as holder:
        holder.bind(("127.0.0.1", 0))
        holder.listen()
        port = holder.getsockname()[1]
        done = subprocess.run(
            [sys.executable, "-m", "cli", "serve", "--workers", "1", "--port", str(port),
             "--data", str(tmp_path)],
            capture_output=True, text=True, timeout=120,
        )  # fmt: skip
    assert done.returncode == 2
    assert f"port {port} on 127.0.0.1 is in use" in done.stderr
    assert "http://" not in done.stdout  # no link for a port this server does not hold
    assert not (tmp_path / "softroom.db").exists()  # nothing was opened


def test_links_carry_the_public_url_then_the_bound_host_then_the_outward_address():
    assert link_base("0.0.0.0", 8000, "https://sim.example.org/") == "https://sim.example.org"
    assert link_base("10.1.2.3", 8000, "") == "http://10.1.2.3:8000"
    assert link_base("::1", 8000, "") == "http://[::1]:8000"
    address = outward_address()
    socket.inet_aton(address)  # an IPv4 address, whatever network this machine has
    assert link_base("0.0.0.0", 8123, "") == f"http://{address}:8123"
