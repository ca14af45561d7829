"""Where ``softroom serve`` listens, and the address its printed links carry.

The socket is bound before the app starts, so a port in use fails at once with a clear message
instead of after the warm-up, and no link is printed for a port this server does not hold
(issue 20, item 5).
"""

from __future__ import annotations

import errno
import os
import socket
from collections.abc import Iterable
from functools import lru_cache

ANY_ADDRESSES = ("0.0.0.0", "::", "")
#: The kernel's queue of connections not yet accepted: a class connecting at once waits there,
#: its TCP handshake done, rather than being refused (docs/decisions/accept-pace.md).
LISTEN_BACKLOG = 2048


class PortInUseError(OSError):
    """The port is held by another process; the message says how to choose another."""


def bind_listener(host: str, port: int) -> socket.socket:
    """A listening TCP socket on (``host``, ``port``), as uvicorn would bind it; PortInUseError
    when another process holds the port."""
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    # IPPROTO_TCP, not 0: asyncio sets TCP_NODELAY only on sockets whose proto says TCP, and an
    # accepted socket inherits its listener's; else Nagle holds a frame for the client's delayed
    # ACK (docs/decisions/tcp-nodelay.md).
    sock = socket.socket(family, socket.SOCK_STREAM, socket.IPPROTO_TCP)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind((host, port))
    except OSError as error:
        sock.close()
        if error.errno == errno.EADDRINUSE:
            raise PortInUseError(
                error.errno,
                f"port {port} on {host} is in use (another softroom serve?): choose another "
                f"with --port N, or make run PORT=N",
            ) from None
        raise
    sock.listen(LISTEN_BACKLOG)
    sock.set_inheritable(True)
    return sock


def keep_kernel_queue(listening: Iterable) -> None:
    """Give each of the ``listening`` sockets (sockets or asyncio's wrappers of them) the
    kernel queue of LISTEN_BACKLOG again: asyncio's server calls ``listen`` with its backlog,
    which is also how many connections it accepts in one pass of the event loop
    (``accepts_per_pass``, kept small; docs/decisions/accept-pace.md)."""
    for each in listening:
        with socket.socket(fileno=os.dup(each.fileno())) as same:  # the same listening socket
            same.listen(LISTEN_BACKLOG)


@lru_cache(maxsize=1)
def outward_address() -> str:
    """This machine's address on the network its default route leaves by (no packet is sent:
    a UDP connect only picks the route), for links when serving on every address; 127.0.0.1
    when there is no such network."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        try:
            probe.connect(("192.0.2.1", 9))  # TEST-NET-1 (RFC 5737): never routed anywhere real
            return probe.getsockname()[0]
        except OSError:
            return "127.0.0.1"


def link_base(host: str, port: int, public_url: str) -> str:
    """The scheme, host and port links start with: ``public_url`` when set; else the address
    others reach this server at (``host``, or the outward address when ``host`` is every
    address)."""
    if public_url:
        return public_url.rstrip("/")
    shown = outward_address() if host in ANY_ADDRESSES else host
    if ":" in shown:
        shown = f"[{shown}]"
    return f"http://{shown}:{port}"
