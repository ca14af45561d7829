"""web.routing: the WebSocket URL a ``moved`` answer carries (SPEC §1.7)."""

from web.routing import socket_url


def test_a_workers_socket_is_its_public_url_with_ws_and_the_endpoint():
    assert socket_url("http://127.0.0.1:8001") == "ws://127.0.0.1:8001/ws"
    assert socket_url("https://sim.example.org/w/1/") == "wss://sim.example.org/w/1/ws"
