"""web.body_limit over real sockets: a body over the limit gets 413 before it is read, by its
Content-Length or by counting its chunks (issue 16). Waits are on the server's answers."""

import asyncio
import dataclasses
import json

import pytest
from wsclient import ADMIN, TIMEOUT, Server

from web.body_limit import body_limit

UPLOAD = 1000  # max_upload_bytes
OVERHEAD = 200  # max_body_overhead_bytes


@pytest.fixture
async def limited(settings):
    changed = dataclasses.replace(
        settings, max_upload_bytes=UPLOAD, max_body_overhead_bytes=OVERHEAD
    )
    async with Server(changed) as running:
        yield running


def _head(method: str, path: str, *headers: str) -> bytes:
    lines = [f"{method} {path} HTTP/1.1", "Host: test", f"Authorization: Bearer {ADMIN}", *headers]
    return ("\r\n".join(lines) + "\r\n\r\n").encode()


async def _response(reader) -> tuple[int, dict]:
    head = await asyncio.wait_for(reader.readuntil(b"\r\n\r\n"), TIMEOUT)
    status = int(head.split(b" ", 2)[1])
    length = next(int(line.split(b":", 1)[1]) for line in head.split(b"\r\n")
                  if line.lower().startswith(b"content-length:"))  # fmt: skip
    body = await asyncio.wait_for(reader.readexactly(length), TIMEOUT)
    return status, json.loads(body)


async def _open(server: Server):
    host, port = server.base.removeprefix("http://").split(":")
    return await asyncio.open_connection(host, int(port))


async def test_a_content_length_over_the_limit_is_413_before_any_of_the_body(limited):
    assert body_limit(limited.settings) == UPLOAD + OVERHEAD
    reader, writer = await _open(limited)
    writer.write(_head("POST", "/api/rooms/upload", "Content-Type: multipart/form-data; "
                       "boundary=x", f"Content-Length: {UPLOAD + OVERHEAD + 1}"))  # fmt: skip
    await writer.drain()  # and not one byte of the body: the answer comes without it
    status, body = await _response(reader)
    assert status == 413 and body["detail"]["code"] == "too_large"
    assert f"{UPLOAD + OVERHEAD + 1} bytes is over this server's limit" in body["detail"]["message"]
    writer.close()


async def test_a_chunked_body_is_413_once_its_chunks_pass_the_limit(limited):
    reader, writer = await _open(limited)
    writer.write(_head("POST", "/api/rooms", "Content-Type: application/json",
                       "Transfer-Encoding: chunked"))  # fmt: skip
    chunk = b" " * 700
    for _ in range(2):  # 1400 bytes: past 1200 on the second
        writer.write(b"%x\r\n%s\r\n" % (len(chunk), chunk))
    await writer.drain()
    status, body = await _response(reader)
    assert status == 413 and "past 1200 bytes" in body["detail"]["message"]
    writer.close()
    assert not limited.registry.rooms
    assert (await limited.http.get("/api/health")).json()["ok"]  # the server goes on


async def test_a_client_that_sends_it_all_still_reads_the_413(limited):
    files = {"file": ("big.obj", b"v 0 0 0\n" * 1000, "application/octet-stream")}
    response = await limited.admin.post("/api/rooms/upload", files=files)
    assert response.status_code == 413 and response.json()["detail"]["code"] == "too_large"
    again = await limited.admin.post("/api/rooms", json={"lattice": {"shape": [4, 4, 4]}})
    assert again.status_code == 201  # a body under the limit, on the same client


async def test_a_chunked_body_under_the_limit_goes_through(limited):
    reader, writer = await _open(limited)
    writer.write(_head("POST", "/api/rooms", "Content-Type: application/json",
                       "Transfer-Encoding: chunked"))  # fmt: skip
    for part in (b'{"lattice": ', b'{"shape": [4, 4, 4]}}'):
        writer.write(b"%x\r\n%s\r\n" % (len(part), part))
    writer.write(b"0\r\n\r\n")
    await writer.drain()
    status, body = await _response(reader)
    assert status == 201, body
    writer.close()
