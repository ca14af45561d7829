// dashboard/force-series.js: each trainee's force over time, live and from a session.
import assert from 'node:assert/strict';
import { test } from 'node:test';
import { ForceSeries } from '../src/dashboard/force-series.js';

const LIMITS = { warningN: 2, damageN: 5 };

test('forces are timed by their tick and measured as magnitudes; a grab starts and ends at zero', () => {
  const s = new ForceSeries();
  s.handle({ type: 'grab_granted', user: 1, seq: 1, node: 4, tick: 1000 }, 1000);
  s.handle({ type: 'forces', tick: 1500, forces: [{ user: 1, force_n: [3, 0, 4] }] }, 1000);
  s.handle({ type: 'force', user: 1, tick: 1600, force_n: [0, -1, 0] }, 1000);
  s.handle({ type: 'grab_ended', user: 1, reason: 'released', tick: 2000 }, 1000);
  assert.deepEqual(s.of(1), { t: [1, 1.5, 1.6, 2], f: [0, 5, 1, 0] });
  assert.equal(s.peak(1), 5);
  assert.deepEqual(s.chartData(1, LIMITS), [
    [1, 1.5, 1.6, 2],
    [0, 5, 1, 0],
    [2, 2, 2, 2],
    [5, 5, 5, 5],
  ]);
  assert.deepEqual(s.of(9), { t: [], f: [] });
  // A trainee with nothing yet: a flat zero over the window up to the newest time, limits drawn.
  assert.deepEqual(s.chartData(9, LIMITS), [
    [0, 2],
    [0, 0],
    [2, 2],
    [5, 5],
  ]);
  assert.deepEqual(new ForceSeries().chartData(9, LIMITS), [[], [], [], []]);
});

test('only the window is kept, and a force older than the last is dropped', () => {
  const s = new ForceSeries({ windowS: 10, maxPoints: 100 });
  for (let i = 0; i <= 30; i++) s.push(1, i, i);
  assert.deepEqual(s.of(1).t, [20, 21, 22, 23, 24, 25, 26, 27, 28, 29, 30]);
  s.push(1, 29.5, 99);
  assert.equal(s.of(1).t.at(-1), 30);
  const few = new ForceSeries({ windowS: 1000, maxPoints: 3 });
  for (let i = 0; i < 10; i++) few.push(2, i, 1);
  assert.deepEqual(few.of(2).t, [7, 8, 9]);
});

test('a replay seeking back starts afresh; users who left go', () => {
  const s = new ForceSeries();
  s.handle({ type: 'replay', tick: 5000 }, 1000);
  s.push(1, 5, 1);
  s.push(2, 5, 1);
  s.keep(new Set([1]));
  assert.deepEqual(s.users(), [1]);
  s.handle({ type: 'replay', tick: 6000 }, 1000);
  assert.deepEqual(s.users(), [1]);
  s.handle({ type: 'replay', tick: 100 }, 1000);
  assert.deepEqual(s.users(), []);
});

test("a session's assessment loads whole, on the room's clock, and live messages leave it", () => {
  const s = new ForceSeries();
  s.load({
    physics_hz: 1000,
    start_tick: 2000,
    trainees: [{ user: 2, name: 'Ana', force_series: { t_s: [0, 0.5, 1], force_n: [0, 3, 1] } }],
    limit_changes: [
      { time_s: 0, warning_n: 2, damage_n: 5 },
      { time_s: 0.4, warning_n: 1, damage_n: 1.5 },
    ],
  });
  assert.deepEqual(s.of(2), { t: [2, 2.5, 3], f: [0, 3, 1] });
  // The limit lines step where the instructor changed them.
  assert.deepEqual(s.chartData(2, { warningN: 9, damageN: 9 }).slice(2), [
    [2, 1, 1],
    [5, 1.5, 1.5],
  ]);
  assert.equal(s.names.get(2), 'Ana');
  s.handle({ type: 'forces', tick: 9000, forces: [{ user: 2, force_n: [9, 9, 9] }] }, 1000);
  s.handle({ type: 'replay', tick: 0 }, 1000);
  s.keep(new Set());
  assert.deepEqual(s.of(2).f, [0, 3, 1]);
  assert.throws(
    () => s.load({ trainees: [{ user: 1, force_series: { t_s: [0], force_n: [] } }] }),
    /1 times, 0 forces/,
  );
});
