// dashboard/depth-budget.js: the depth a room can afford from its measured ticks.
import assert from 'node:assert/strict';
import { test } from 'node:test';
import { BUDGET_WINDOW, DepthBudget, TICK_BUDGET_SHARE } from '../src/dashboard/depth-budget.js';

const stats = (tick_ms, active_nodes) => ({ tick_ms, active_nodes });

test('without a tick under a grab nothing is predicted and any depth is allowed', () => {
  const b = new DepthBudget();
  b.push(stats(0.01, 0), { depth: 5 });
  assert.deepEqual(b.check(64, { nodeTotal: 13500, physicsHz: 1000 }), {
    allowed: 64,
    predictedMs: null,
    budgetMs: TICK_BUDGET_SHARE,
    measured: false,
  });
});

test('the busiest tick scales with the depth cubed up to the whole organ, and bounds the depth', () => {
  const b = new DepthBudget();
  b.push(stats(0.1, 1000), { depth: 5 });
  b.push(stats(0.05, 200), { depth: 5 }); // a quieter tick does not count
  assert.ok(Math.abs(b.predictTickMs(10, 1e9) - 0.8) < 1e-12); // 8× the nodes
  assert.ok(Math.abs(b.predictTickMs(64, 13500) - 1.35) < 1e-12); // the whole box
  const verdict = b.check(64, { nodeTotal: 13500, physicsHz: 1000 });
  assert.equal(verdict.allowed, 10); // 0.8 ms at depth 10 fits 0.8 ms; 11 does not
  assert.equal(verdict.measured, true);
  assert.equal(b.check(8, { nodeTotal: 13500, physicsHz: 1000 }).allowed, 8);
});

test('old measurements leave the window', () => {
  const b = new DepthBudget();
  b.push(stats(5, 5000), { depth: 5 });
  for (let i = 0; i < BUDGET_WINDOW; i++) b.push(stats(0.1, 1000), { depth: 5 });
  assert.equal(b.busiest().activeNodes, 1000);
});
