"""The tests' own database servers (loadtest.services): a real redis-server on a free port."""

import socket

import pytest

from loadtest.services import RedisServer, redis_binary


@pytest.fixture
def binary():
    found = redis_binary()
    if found is None:
        pytest.skip("redis-server is not installed")
    return found


def test_a_redis_whose_picked_port_was_taken_first_starts_on_another(binary):
    taken = socket.socket()
    taken.bind(("127.0.0.1", 0))
    taken.listen()
    server = RedisServer(binary)
    server.port = taken.getsockname()[1]  # as if another process bound it after the pick
    try:
        server.start()
        assert server.port != taken.getsockname()[1]
        with socket.create_connection(("127.0.0.1", server.port), timeout=5) as probe:
            probe.sendall(b"PING\r\n")
            assert probe.recv(16).startswith(b"+PONG")
    finally:
        server.remove()
        taken.close()


def test_a_restart_keeps_its_port_even_if_it_cannot_have_it(binary):
    server = RedisServer(binary)
    server.start()
    port = server.port
    server.stop()
    taken = socket.socket()
    taken.bind(("127.0.0.1", port))
    taken.listen()
    try:
        with pytest.raises(RuntimeError, match="Address already in use"):
            server.start()
        assert server.port == port
    finally:
        taken.close()
        server.remove()
