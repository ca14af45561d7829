"""web.listening: the socket bound before the app starts, and the links' address."""

from __future__ import annotations

import asyncio
import dataclasses
import itertools
import socket
import struct
import subprocess
import sys

import pytest
from wsclient import Server

from web.listening import (
    LISTEN_BACKLOG,
    PortInUseError,
    bind_listener,
    keep_kernel_queue,
    link_base,
    outward_address,
)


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


def _kernel_queue(sock) -> int:
    """The listening socket's accept queue limit, as Linux reports it (TCP_INFO's tcpi_sacked
    for a listening socket)."""
    info = sock.getsockopt(socket.IPPROTO_TCP, socket.TCP_INFO, 104)
    return struct.unpack_from("I", info, 28)[0]


async def test_an_accepted_connection_sends_without_waiting_for_the_peers_ack():
    # Nagle's algorithm held a state frame until the client's delayed ACK (40 ms on Linux).
    listener = bind_listener("127.0.0.1", 0)
    accepted: asyncio.Future = asyncio.get_running_loop().create_future()

    async def on_connect(reader, writer) -> None:
        sock = writer.get_extra_info("socket")
        accepted.set_result(sock.getsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY))
        writer.close()

    server = await asyncio.start_server(on_connect, sock=listener)
    try:
        _reader, writer = await asyncio.open_connection("127.0.0.1", listener.getsockname()[1])
        assert await asyncio.wait_for(accepted, 10) != 0
        writer.close()
    finally:
        server.close()
        await server.wait_closed()


@pytest.mark.skipif(sys.platform != "linux", reason="TCP_INFO's listening fields are Linux's")
def test_the_kernel_queue_is_given_back_after_asyncio_shortens_it():
    listener = bind_listener("127.0.0.1", 0)
    try:
        assert _kernel_queue(listener) == LISTEN_BACKLOG
        listener.listen(4)  # what asyncio's server does with its backlog (accepts_per_pass)
        assert _kernel_queue(listener) == 4
        keep_kernel_queue([listener])
        assert _kernel_queue(listener) == LISTEN_BACKLOG
    finally:
        listener.close()


@pytest.mark.skipif(sys.platform != "linux", reason="TCP_INFO's listening fields are Linux's")
async def test_a_burst_of_connections_is_accepted_a_few_a_pass_from_a_long_kernel_queue(
    settings,
):
    async with Server(dataclasses.replace(settings, accepts_per_pass=4)) as running:
        [listening] = running.server.servers[0].sockets
        assert _kernel_queue(listening) == LISTEN_BACKLOG
        guard = running.app.state.guard
        port = listening.getsockname()[1]
        before = guard.open_count
        # Connected in the kernel while the loop runs nothing else: all wait in its queue.
        burst = [socket.create_connection(("127.0.0.1", port)) for _ in range(20)]
        try:
            counts = [guard.open_count - before]
            while counts[-1] < len(burst) and len(counts) < 200:
                await asyncio.sleep(0)  # one pass of the event loop
                counts.append(guard.open_count - before)
            steps = [b - a for a, b in itertools.pairwise(counts)]
            assert counts[-1] == len(burst)
            assert max(steps) <= 4
        finally:
            for each in burst:
                each.close()
