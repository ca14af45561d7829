"""deploy/nginx/softroom.conf in front of ``softroom serve --workers 2`` (issue 21 item 4): the
file docker-compose.yml mounts, run by a real nginx with the compose services' addresses
replaced by loopback ports and a self-signed certificate. REST and WebSocket joins go through
TLS to any worker; a client follows ``moved`` to the owner's ``/w/1-<k>/ws`` route."""

from __future__ import annotations

import os
import shutil
import socket
import ssl
import subprocess
import time
from pathlib import Path

import httpx
import pytest
from cluster import ADMIN, Cluster, free_ports, until

from loadtest.client import ScriptedClient

CONF = Path(__file__).parents[2] / "deploy" / "nginx" / "softroom.conf"
NGINX = shutil.which("nginx") or ("/usr/sbin/nginx" if Path("/usr/sbin/nginx").exists() else None)
OPENSSL = shutil.which("openssl")

# In CI (.ci/run installs both) a missing binary fails the test instead of skipping it.
pytestmark = pytest.mark.skipif(
    (NGINX is None or OPENSSL is None) and os.environ.get("CI") != "true",
    reason="nginx or openssl is not installed (Debian: apt-get install nginx openssl)",
)


class Proxy:
    """nginx on ``https_port`` (and ``http_port``) with CONF for the workers at ``ports``."""

    def __init__(self, root: Path, https_port: int, ports: list[int]) -> None:
        self.root, self.https_port = root, https_port
        self.http_port = free_ports(1)
        site = CONF.read_text()
        # docker-compose.yml's services, each worker on loopback (server2's stand in for 1's)
        for replica in (1, 2):
            for k, port in enumerate(ports):
                site = site.replace(f"server{replica}:{8000 + k}", f"127.0.0.1:{port}")
        site = site.replace("listen 443 ssl;", f"listen 127.0.0.1:{https_port} ssl;")
        site = site.replace("listen 80;", f"listen 127.0.0.1:{self.http_port};")
        site = site.replace("/etc/nginx/certs", str(root))
        (root / "site.conf").write_text(site)
        (root / "nginx.conf").write_text(
            f"daemon off; pid {root}/nginx.pid; error_log {root}/error.log;\n"
            "events {}\n"
            f"http {{ access_log off; client_body_temp_path {root}/body; "
            f"proxy_temp_path {root}/proxy; include {root}/site.conf; }}\n"
        )

    def start(self) -> Proxy:
        subprocess.run([OPENSSL, "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-days", "1",
                        "-subj", "/CN=127.0.0.1", "-addext", "subjectAltName=IP:127.0.0.1",
                        "-keyout", str(self.root / "privkey.pem"),
                        "-out", str(self.root / "fullchain.pem")],
                       check=True, capture_output=True)  # fmt: skip
        self.process = subprocess.Popen([NGINX, "-p", str(self.root), "-c",
                                         str(self.root / "nginx.conf")],
                                        stderr=subprocess.PIPE, text=True)  # fmt: skip
        until(self._listening, what="nginx listening")
        return self

    def _listening(self) -> bool:
        assert self.process.poll() is None, self.process.stderr.read()
        with socket.socket() as probe:
            return probe.connect_ex(("127.0.0.1", self.https_port)) == 0

    def stop(self) -> None:
        self.process.terminate()
        self.process.wait(10)
        self.process.stderr.close()


@pytest.fixture(scope="module")
def proxied(tmp_path_factory):
    root = tmp_path_factory.mktemp("proxy")
    https_port = free_ports(1)
    worker_url = f"https://127.0.0.1:{https_port}/w/1-{{worker}}"
    cluster = Cluster(root / "data", env={"SOFTROOM_WORKER_URL": worker_url}).start()
    proxy = Proxy(root, https_port, [cluster.port, cluster.port + 1]).start()
    yield cluster, proxy
    proxy.stop()
    cluster.stop()


async def test_rooms_are_made_and_joined_through_nginx_over_tls(proxied, monkeypatch):
    cluster, proxy = proxied
    monkeypatch.setenv("SSL_CERT_FILE", str(proxy.root / "fullchain.pem"))  # websockets' TLS
    base = f"https://127.0.0.1:{proxy.https_port}"
    auth = {"Authorization": f"Bearer {ADMIN}"}
    trusted = ssl.create_default_context(cafile=str(proxy.root / "fullchain.pem"))
    with httpx.Client(base_url=base, verify=trusted, headers=auth, timeout=30) as http:
        assert http.get("/api/health").status_code == 200
        assert httpx.get(f"http://127.0.0.1:{proxy.http_port}/").status_code == 301
        # Rooms go to the least-loaded worker by measured load (docs/decisions/workers.md), so
        # on a busy machine two in a row may land on one worker: make them until both own one.
        both, rooms = {cluster.worker_id(0), cluster.worker_id(1)}, []
        for name in ("north", "south", "east", "west", "up", "down"):
            made = http.post("/api/rooms", json={"lattice": {"shape": [6, 4, 6]}, "room": name})
            assert made.status_code == 201, made.text
            rooms.append(name)
            until(lambda: sum(w.rooms for w in cluster.directory.workers()) == len(rooms),
                  what="the workers announcing their rooms")  # fmt: skip
            if {cluster.owner(room) for room in rooms} == both:
                break
        tokens = {
            room: http.post(f"/api/rooms/{room}/invitations",
                            json={"role": "observer", "name": "Ida"}).json()["token"]
            for room in rooms
        }  # fmt: skip
    owners = {room: cluster.owner(room) for room in rooms}
    assert set(owners.values()) == both
    for room in rooms:
        client = ScriptedClient(f"wss://127.0.0.1:{proxy.https_port}/ws", room, tokens[room],
                                "Ida", time.perf_counter(), compression=None)  # fmt: skip
        assert await client.connect(timeout_s=30)
        k = [cluster.worker_id(0), cluster.worker_id(1)].index(owners[room])
        # Either nginx's choice served the room at once, or the client was moved to its route.
        assert client.joined_url in (
            f"wss://127.0.0.1:{proxy.https_port}/ws",
            f"wss://127.0.0.1:{proxy.https_port}/w/1-{k}/ws",
        )
        assert client.counters.moves == (client.joined_url.count("/w/") == 1)
        await client.ws.close()
        # Through the other worker's route: moved to the owner's, through nginx.
        wrong = ScriptedClient(
            f"wss://127.0.0.1:{proxy.https_port}/w/1-{1 - k}/ws",
            room,
            tokens[room],
            "Ida",
            time.perf_counter(),
            compression=None,
        )
        assert await wrong.connect(timeout_s=30)
        assert wrong.joined_url == f"wss://127.0.0.1:{proxy.https_port}/w/1-{k}/ws"
        assert wrong.counters.moves == 1
        await wrong.ws.close()
