// Connection: join first, pings, acks, reconnect and resume, final closes (SPEC §1.5, §9.2).
import assert from 'node:assert/strict';
import { test } from 'node:test';
import {
  PROTOCOL_VERSION,
  decodeControl,
  encodeControl,
  encodeSnapshot,
  encodeWelcome,
} from '../../protocol/js/wire/index.js';
import { Connection, WATCHER_ACK_INTERVAL_MS } from '../src/net/connection.js';
import { grid, welcomeMessage } from './fixtures.mjs';

class FakeSocket {
  static all = [];
  constructor(url) {
    this.url = url;
    this.sent = [];
    this.closed = null;
    FakeSocket.all.push(this);
    queueMicrotask(() => this.onopen?.());
  }
  send(text) {
    this.sent.push(decodeControl(text, 'client'));
  }
  close(code = 1000, reason = '') {
    this.closed = { code, reason };
    queueMicrotask(() => this.onclose?.({ code, reason }));
  }
  serverSends(data) {
    this.onmessage?.({
      data: typeof data === 'string' ? data : data.buffer.slice(data.byteOffset, data.byteOffset + data.byteLength),
    });
  }
  serverCloses(code, reason = '') {
    this.onclose?.({ code, reason });
  }
}

const tick = () => new Promise((r) => setTimeout(r, 0));
const { rest, triangle } = grid(3, 3);

function open(options = {}) {
  FakeSocket.all = [];
  const c = new Connection({
    url: 'ws://x/ws',
    room: 'r1',
    role: 'trainee',
    credentials: 'tok',
    name: 'Bo',
    WebSocketImpl: FakeSocket,
    pingIntervalMs: 10_000,
    ...options,
  });
  return c.open();
}

test('joins first, then pings, and acks frames', async () => {
  const c = open();
  const welcomes = [];
  const frames = [];
  c.on('welcome', (f) => welcomes.push(f)).on('frame', (f) => frames.push(f));
  await tick();
  const ws = FakeSocket.all[0];
  assert.equal(ws.sent[0].type, 'join');
  assert.deepEqual(
    { room: ws.sent[0].room, credentials: ws.sent[0].credentials, client: ws.sent[0].client },
    { room: 'r1', credentials: 'tok', client: 'Bo' },
  );
  assert.equal(c.state, 'joining');
  assert.equal(c.send({ type: 'release' }), null); // not live yet
  ws.serverSends(encodeWelcome(welcomeMessage(), rest, triangle));
  assert.equal(c.state, 'live');
  assert.equal(welcomes.length, 1);
  assert.equal(ws.sent.at(-1).type, 'ping');
  ws.serverSends(encodeSnapshot(1, 0, 0, new Float32Array(rest.length), { displacement: true }));
  assert.equal(frames.length, 1);
  c.ack(1);
  assert.deepEqual(ws.sent.at(-1), { type: 'ack', seq: ws.sent.at(-1).seq, frame: 1 });
  const ping = ws.sent.find((m) => m.type === 'ping');
  ws.serverSends(encodeControl({ type: 'pong', seq: ping.seq, time_s: ping.time_s, server_time_s: 0 }));
  assert.ok(c.rttMs >= 0);
  c.close();
});

test('a trainee acks every frame; a watcher at most every WATCHER_ACK_INTERVAL_MS unless urgent', async () => {
  for (const role of ['trainee', 'observer', 'instructor']) {
    let now = 1000;
    const c = open({ role, now: () => now });
    await tick();
    const ws = FakeSocket.all[0];
    ws.serverSends(encodeWelcome(welcomeMessage(), rest, triangle));
    const acks = () => ws.sent.filter((m) => m.type === 'ack').map((m) => m.frame);
    for (let frame = 1; frame <= 9; frame++) {
      c.ack(frame);
      now += 33;
    }
    c.ack(10, { urgent: true });
    now += WATCHER_ACK_INTERVAL_MS;
    c.ack(11);
    const expected = role === 'trainee' ? [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11] : [1, 9, 10, 11];
    assert.deepEqual(acks(), expected, role);
    c.close();
  }
});

test('reconnects by itself after a drop and joins again with its resume token', async () => {
  const c = open();
  await tick();
  assert.equal(FakeSocket.all[0].sent[0].resume_token, undefined); // a first join has none
  FakeSocket.all[0].serverSends(
    encodeWelcome(welcomeMessage({ resume_token: 'T0ken-of-the-1st-join' }), rest, triangle),
  );
  FakeSocket.all[0].serverCloses(1006);
  assert.equal(c.state, 'reconnecting');
  await new Promise((r) => setTimeout(r, 300));
  assert.equal(FakeSocket.all.length, 2);
  assert.equal(FakeSocket.all[1].sent[0].type, 'join');
  assert.equal(FakeSocket.all[1].sent[0].client, 'Bo');
  assert.equal(FakeSocket.all[1].sent[0].resume_token, 'T0ken-of-the-1st-join');
  FakeSocket.all[1].serverSends(encodeWelcome(welcomeMessage(), rest, triangle));
  assert.equal(c.state, 'live');
  assert.equal(c.connects, 2);
  c.close();
});

test('does not reconnect after removed, unauthorised or replaced', async () => {
  for (const code of [4003, 4004, 4011]) {
    const c = open();
    await tick();
    FakeSocket.all[0].serverCloses(code, 'no');
    assert.equal(c.state, 'closed');
    await new Promise((r) => setTimeout(r, 300));
    assert.equal(FakeSocket.all.length, 1);
  }
});

test('a state frame that does not decode closes with 4000 (and reconnects)', async () => {
  const c = open();
  const errors = [];
  c.on('protocol_error', (e) => errors.push(e.code));
  await tick();
  FakeSocket.all[0].serverSends(encodeWelcome(welcomeMessage(), rest, triangle));
  FakeSocket.all[0].serverSends(new Uint8Array([0x53, 0x52, PROTOCOL_VERSION, 2, 0, 0, 0, 0]));
  assert.deepEqual(errors, ['truncated']);
  assert.equal(FakeSocket.all[0].closed.code, 4000);
  c.close();
});
