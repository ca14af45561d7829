// Connection: following `moved` to the server that serves the room, bounded, and back to the
// URL it started from after a drop (SPEC §1.7).
import assert from 'node:assert/strict';
import { test } from 'node:test';
import { CLOSE_CODES, decodeControl, encodeControl, encodeWelcome } from '../../protocol/js/wire/index.js';
import { Connection, MAX_MOVES } from '../src/net/connection.js';
import { grid, welcomeMessage } from './fixtures.mjs';

class FakeSocket {
  static all = [];
  constructor(url) {
    this.url = url;
    this.sent = [];
    FakeSocket.all.push(this);
    queueMicrotask(() => this.onopen?.());
  }
  send(text) {
    this.sent.push(decodeControl(text, 'client'));
  }
  close(code = 1000, reason = '') {
    queueMicrotask(() => this.onclose?.({ code, reason }));
  }
  serverSends(data) {
    this.onmessage?.({
      data: typeof data === 'string' ? data : data.buffer.slice(data.byteOffset, data.byteOffset + data.byteLength),
    });
  }
  /** The answer of a server that does not serve the room: `moved`, then close 4012. */
  movesTo(location) {
    const seq = this.sent[0].seq;
    const error = { type: 'error', seq, code: 'moved', message: 'elsewhere' };
    this.serverSends(encodeControl(location ? { ...error, location } : error));
    this.onclose?.({ code: CLOSE_CODES.moved, reason: 'moved' });
  }
}

const tick = () => new Promise((r) => setTimeout(r, 0));
const { rest, triangle } = grid(3, 3);

function open() {
  FakeSocket.all = [];
  return new Connection({
    url: 'ws://front/ws',
    room: 'r1',
    role: 'trainee',
    credentials: 'tok',
    name: 'Bo',
    WebSocketImpl: FakeSocket,
    pingIntervalMs: 10_000,
  }).open();
}

test('a moved join is sent again, at once, to the location', async () => {
  const c = open();
  await tick();
  FakeSocket.all[0].movesTo('ws://worker-1/ws');
  await tick();
  assert.equal(FakeSocket.all.length, 2);
  assert.equal(FakeSocket.all[1].url, 'ws://worker-1/ws');
  await tick();
  assert.equal(FakeSocket.all[1].sent[0].type, 'join');
  FakeSocket.all[1].serverSends(encodeWelcome(welcomeMessage(), rest, triangle));
  assert.equal(c.state, 'live');
  assert.equal(c.moves, 0);
  c.close();
});

test('after a drop it starts again from its own URL, not where it was moved', async () => {
  const c = open();
  await tick();
  FakeSocket.all[0].movesTo('ws://worker-1/ws');
  await tick();
  await tick();
  const moved = FakeSocket.all[1];
  moved.serverSends(encodeWelcome(welcomeMessage({ resume_token: 'T0ken-of-the-1st-join' }), rest, triangle));
  moved.onclose({ code: 1006, reason: 'worker killed' });
  await new Promise((r) => setTimeout(r, 300)); // the first reconnect's delay, 250 ms
  const again = FakeSocket.all[2];
  assert.equal(again.url, 'ws://front/ws');
  await tick();
  assert.equal(again.sent[0].resume_token, 'T0ken-of-the-1st-join'); // resumes wherever it lands
  c.close();
});

test('moved without a location (a room being taken over) waits, then retries where it started', async () => {
  const c = open();
  await tick();
  FakeSocket.all[0].movesTo(undefined);
  await tick();
  assert.equal(FakeSocket.all.length, 1); // not at once
  assert.equal(c.state, 'reconnecting');
  await new Promise((r) => setTimeout(r, 300));
  assert.equal(FakeSocket.all[1].url, 'ws://front/ws');
  c.close();
});

test(`at most ${MAX_MOVES} moves in a row, then it waits and starts from its own URL`, async () => {
  const c = open();
  for (let hop = 0; hop < MAX_MOVES; hop++) {
    await tick();
    FakeSocket.all.at(-1).movesTo(`ws://worker-${hop}/ws`);
    await tick();
  }
  assert.equal(FakeSocket.all.length, MAX_MOVES + 1);
  assert.equal(FakeSocket.all.at(-1).url, `ws://worker-${MAX_MOVES - 1}/ws`);
  await tick();
  FakeSocket.all.at(-1).movesTo('ws://worker-loop/ws'); // one too many: not followed at once
  await tick();
  assert.equal(FakeSocket.all.length, MAX_MOVES + 1);
  await new Promise((r) => setTimeout(r, 300));
  assert.equal(FakeSocket.all.at(-1).url, 'ws://front/ws');
  c.close();
});
