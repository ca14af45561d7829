// dashboard/people.js: each user's force history and its sparkline.
import assert from 'node:assert/strict';
import { test } from 'node:test';
import { ForceHistory, sparklinePoints } from '../src/dashboard/people.js';

test('a history keeps the latest samples per user and forgets those who left', () => {
  const h = new ForceHistory(3);
  for (const v of [1, 2, 3, 4]) h.push(7, v);
  h.push(8, 0.5);
  assert.deepEqual(h.of(7), [2, 3, 4]);
  h.keep(new Set([7]));
  assert.deepEqual(h.of(8), []);
});

test('the sparkline puts the newest sample at the right and a force at the top of the scale at the top', () => {
  const points = sparklinePoints([0, 5], { width: 100, height: 20, size: 3, top: 5 });
  assert.equal(points, '50.0,20.0 100.0,0.0');
  // A force over the scale's top raises the top: every point stays inside the box.
  const over = sparklinePoints([10, 5], { width: 100, height: 20, size: 2, top: 5 });
  assert.equal(over, '0.0,0.0 100.0,10.0');
});
