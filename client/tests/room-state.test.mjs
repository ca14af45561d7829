// RoomState: the room as the control messages describe it (SPEC §7).
import assert from 'node:assert/strict';
import { test } from 'node:test';
import { RoomState, userColour } from '../src/state/room-state.js';
import { SETTINGS, welcomeMessage } from './fixtures.mjs';

function room() {
  const r = new RoomState();
  r.welcome(welcomeMessage(), 'Bo');
  return r;
}

test('the welcome lists me and the others', () => {
  const r = room();
  assert.equal(r.self, 3);
  assert.deepEqual([...r.users.keys()].sort(), [1, 3]);
  assert.equal(r.name(3), 'Bo');
  assert.equal(r.name(1), 'Ana');
});

test('grabs, locks and forces follow the events', () => {
  const r = room();
  r.handle({ type: 'grab_granted', user: 1, seq: 4, node: 42, tick: 10 });
  r.handle({ type: 'lock', user: 1, held: true, nodes: [42, 43] });
  assert.equal(r.users.get(1).grab, 42);
  assert.equal(r.holderOf(43), 1);
  r.handle({ type: 'force', user: 1, tick: 11, force_n: [0, -0.5, 0] });
  assert.deepEqual(r.users.get(1).force, [0, -0.5, 0]);
  r.handle({ type: 'grab_ended', user: 1, reason: 'released', tick: 20 });
  r.handle({ type: 'lock', user: 1, held: false, nodes: [42, 43] });
  assert.equal(r.users.get(1).grab, null);
  assert.equal(r.users.get(1).force, null);
  assert.equal(r.holderOf(42), null);
});

test("an observer takes every hand's force from one forces message", () => {
  const r = room();
  r.handle({ type: 'grab_granted', user: 1, seq: 4, node: 42, tick: 10 });
  r.handle({ type: 'grab_granted', user: 3, seq: 5, node: 7, tick: 10 });
  r.handle({
    type: 'forces',
    tick: 11,
    forces: [
      { user: 1, force_n: [0, -0.5, 0] },
      { user: 3, force_n: [0.1, 0, 0] },
      { user: 9, force_n: [1, 1, 1] },
    ],
  });
  assert.deepEqual(r.users.get(1).force, [0, -0.5, 0]);
  assert.deepEqual(r.users.get(3).force, [0.1, 0, 0]);
  assert.equal(r.users.has(9), false); // a user not in the room is ignored, not added
  r.handle({ type: 'grab_ended', user: 3, reason: 'released', tick: 20 });
  r.handle({ type: 'forces', tick: 21, forces: [{ user: 3, force_n: [5, 5, 5] }] });
  assert.equal(r.users.get(3).force, null); // no force without a grab
});

test('a refused grab says who holds the node', () => {
  const r = room();
  r.handle({ type: 'grab_refused', user: 3, seq: 7, code: 'node_locked', holder: 1 });
  assert.equal(r.lastRefusal.holder, 1);
  assert.equal(r.refusalText(), 'grab refused: held by Ana');
  assert.match(r.events.at(-1).text, /held by Ana/);
  r.handle({ type: 'grab_refused', user: 3, seq: 8, code: 'frozen' });
  assert.equal(r.refusalText(), 'grab refused: frozen');
});

test('without a holder, a refusal falls back to the lock it knows', () => {
  const r = room();
  r.handle({ type: 'grab_granted', user: 1, seq: 4, node: 42, tick: 10 });
  r.handle({ type: 'grab_refused', user: 3, seq: 7, code: 'node_locked' });
  assert.equal(r.refusalText(42), 'grab refused: held by Ana');
});

test('others refused are logged, not mine', () => {
  const r = room();
  r.handle({ type: 'grab_refused', user: 1, seq: 2, code: 'node_locked' });
  assert.equal(r.lastRefusal, null);
  assert.match(r.events.at(-1).text, /Ana's grab refused/);
});

test('users come and go; stats fill the table', () => {
  const r = room();
  r.handle({ type: 'roster', joined: [{ user: 5, name: 'Cy', role: 'observer' }], left: [] });
  r.handle({
    type: 'stats',
    tick: 1,
    time_s: 0.1,
    tick_ms: 0.2,
    physics_hz: 1000,
    active_nodes: 19,
    bytes_out_per_s: 100,
    clients: [{ user: 5, latency_ms: 2.5, bytes_per_s: 50, frame_lag: 1 }],
  });
  assert.equal(r.users.get(5).latency_ms, 2.5);
  assert.equal(r.stats.active_nodes, 19);
  r.handle({ type: 'grab_granted', user: 5, seq: 1, node: 9, tick: 2 });
  r.handle({ type: 'roster', joined: [], left: [{ user: 5, reason: 'removed' }] });
  assert.equal(r.users.has(5), false);
  assert.equal(r.holderOf(9), null);
  assert.match(r.events.at(-1).text, /Cy left \(removed\)/);
});

test('a roster applies its joins, then its leaves, and a crowd is one line', () => {
  const r = room();
  const crowd = Array.from({ length: 40 }, (_, k) => ({ user: 10 + k, name: `o${k}`, role: 'observer' }));
  const before = r.events.length;
  r.handle({
    type: 'roster',
    joined: [...crowd, { user: 7, name: 'Di', role: 'trainee' }],
    left: [{ user: 7, reason: 'left' }],
  });
  assert.equal(r.users.has(7), false); // came and went within the one roster
  assert.ok(crowd.every((u) => r.users.get(u.user)?.name === u.name));
  assert.deepEqual(
    r.events.slice(before).map((e) => e.text),
    ['41 users joined', 'Di left (left)'],
  );
});

test('room_changed replaces the settings', () => {
  const r = room();
  r.handle({
    type: 'room_changed',
    user: 1,
    seq: 3,
    change: 'freeze',
    tick: 9,
    settings: { ...SETTINGS, frozen: true },
  });
  assert.equal(r.settings.frozen, true);
});

test('user colours differ and are valid', () => {
  const a = userColour(1);
  const b = userColour(2);
  assert.notEqual(a.hex, b.hex);
  assert.ok(a.hex >= 0 && a.hex <= 0xffffff);
  assert.match(a.css, /^hsl\(/);
});

test('a late joiner takes the grabs in force from REST, unless an event told it first', () => {
  const r = room();
  r.handle({ type: 'roster', joined: [{ user: 5, name: 'Cy', role: 'trainee' }], left: [] });
  r.handle({ type: 'grab_ended', user: 5, reason: 'released', tick: 3 });
  r.seedGrabs([
    { user: 1, grab_node: 77 },
    { user: 5, grab_node: 12 },
    { user: 99, grab_node: 1 },
  ]);
  assert.equal(r.users.get(1).grab, 77);
  assert.equal(r.holderOf(77), 1);
  assert.equal(r.users.get(5).grab, null); // the event is newer than any REST answer
});

test("breaches are kept and logged with the user's name; a replay's position is kept", () => {
  const r = room();
  r.handle({ type: 'force_breach', user: 1, tick: 1200, level: 'damage', force_n: 6.25 });
  assert.equal(r.breaches.length, 1);
  assert.equal(r.events.at(-1).kind, 'force_breach');
  assert.equal(r.events.at(-1).text, 'Ana over the damage limit: 6.25 N (tick 1200)');
  assert.equal(r.replay, null);
  r.handle({ type: 'room_changed', user: 0, seq: 0, change: 'assessment', tick: 0, settings: SETTINGS });
  assert.equal(r.events.at(-1).text, 'the server: assessment (tick 0)');
  const replay = { type: 'replay', tick: 5, start_tick: 0, end_tick: 10, playing: true, speed: 2 };
  r.handle(replay);
  assert.equal(r.replay, replay);
});
