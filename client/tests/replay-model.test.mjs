// replay/replay-model.js: the replay's position, controls, hash status and timeline.
import assert from 'node:assert/strict';
import { test } from 'node:test';
import { decodeBinary, encodeWelcome } from '../../protocol/js/wire/index.js';
import {
  followPoint,
  fractionOf,
  hashStatus,
  playCommand,
  positionText,
  SPEEDS,
  seekCommand,
  speedCommand,
  tickAt,
  timelineTracks,
} from '../src/replay/replay-model.js';
import { RoomState } from '../src/state/room-state.js';
import { TissueState } from '../src/state/tissue-state.js';
import { grid, welcomeMessage } from './fixtures.mjs';

const REPLAY = {
  type: 'replay',
  tick: 3000,
  start_tick: 1000,
  end_tick: 21000,
  playing: false,
  speed: 1,
  checked_tick: 1000,
  mismatch_tick: null,
  truncated: false,
};

test('the scrub bar maps ticks to its span and back, inside it', () => {
  assert.equal(fractionOf(3000, REPLAY), 0.1);
  assert.equal(fractionOf(0, REPLAY), 0);
  assert.equal(fractionOf(99999, REPLAY), 1);
  assert.equal(tickAt(0.5, REPLAY), 11000);
  assert.equal(tickAt(-1, REPLAY), 1000);
  assert.equal(tickAt(0.123457, REPLAY), 3469);
  assert.equal(fractionOf(5, { start_tick: 5, end_tick: 5 }), 0);
});

test('the controls make their requests; out-of-range values are refused here', () => {
  assert.deepEqual(seekCommand(3469.4, REPLAY), { type: 'replay_seek', tick: 3469 });
  assert.throws(() => seekCommand(21001, REPLAY), /spans 1000–21000/);
  assert.throws(() => seekCommand('x', REPLAY), /spans/);
  assert.deepEqual(SPEEDS, [0.25, 0.5, 1, 2, 4, 8]);
  for (const s of SPEEDS) assert.deepEqual(speedCommand(String(s)), { type: 'replay_speed', speed: s });
  assert.throws(() => speedCommand(-1), /from 0.25 to 8/);
  assert.throws(() => speedCommand(16), /from 0.25 to 8/);
  assert.deepEqual(playCommand(REPLAY), { type: 'replay_play' });
  assert.deepEqual(playCommand({ ...REPLAY, playing: true }), { type: 'replay_pause' });
  assert.equal(positionText(REPLAY, 1000), '2.0 s of 20.0 s · paused');
  assert.equal(positionText({ ...REPLAY, playing: true, speed: 0.25 }, 1000), '2.0 s of 20.0 s · playing at 0.25×');
});

test('the hash status says a mismatch, never hides it, and a truncated recording', () => {
  assert.equal(hashStatus(REPLAY).key, 'unchecked');
  const ok = hashStatus({ ...REPLAY, checked_tick: 6000 });
  assert.deepEqual(ok, { key: 'ok', text: 'recorded hashes match up to tick 6000 (5.0 s)' });
  const bad = hashStatus({ ...REPLAY, checked_tick: 6000, mismatch_tick: 7000, truncated: true });
  assert.equal(bad.key, 'mismatch');
  assert.match(bad.text, /hash mismatch at tick 7000 \(6\.0 s\).*not what was recorded/);
  assert.match(bad.text, /cut short/);
  assert.equal(bad.truncated, true);
});

test("the timeline has each trainee's grasps, attempts and breaches in ticks, once each", () => {
  const assessment = {
    physics_hz: 1000,
    start_tick: 1000,
    trainees: [
      {
        user: 2,
        name: 'Ana',
        grasps: [{ number: 1, start_s: 1, end_s: 2.5 }],
        attempts: [{ number: 1, start_s: 1, end_s: 4, passed: false }],
      },
      { user: 3, name: 'Bo' },
    ],
    breaches: [{ user: 2, tick: 2400, time_s: 1.4, level: 'warning', force_n: 2.1 }],
  };
  const seen = [
    { type: 'force_breach', user: 2, tick: 2400, level: 'warning', force_n: 2.1 },
    { type: 'force_breach', user: 2, tick: 2300, level: 'damage', force_n: 6 },
    { type: 'force_breach', user: 7, tick: 5000, level: 'warning', force_n: 3 },
  ];
  const [ana, bo, other] = timelineTracks(assessment, seen);
  assert.deepEqual(ana.grasps, [{ number: 1, from: 2000, to: 3500 }]);
  assert.deepEqual(ana.attempts, [{ number: 1, from: 2000, to: 5000, passed: false }]);
  assert.deepEqual(
    ana.breaches.map((b) => [b.tick, b.level]),
    [
      [2300, 'damage'],
      [2400, 'warning'],
    ],
  );
  assert.deepEqual([bo.name, bo.grasps, bo.breaches], ['Bo', [], []]);
  assert.equal(other.name, 'user 7');
  assert.deepEqual(timelineTracks(null, []), []);
});

test('following a trainee looks at the node she holds, nowhere while she holds none', () => {
  const { rest, triangle } = grid(4, 3);
  const tissue = new TissueState(decodeBinary(encodeWelcome(welcomeMessage(), rest, triangle)));
  const room = new RoomState();
  room.welcome(welcomeMessage({ role: 'instructor' }), 'Teacher');
  assert.equal(followPoint(room, tissue, 1), null);
  room.handle({ type: 'grab_granted', user: 1, seq: 1, node: 5, tick: 3 });
  const [x, y, z] = followPoint(room, tissue, 1);
  assert.deepEqual([x, y, z], Array.from(rest.subarray(15, 18)));
  assert.equal(followPoint(room, tissue, 99), null);
  assert.equal(followPoint(room, null, 1), null);
});
