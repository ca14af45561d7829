import assert from 'node:assert/strict';
import { test } from 'node:test';
import { RESOLUTION_DEFAULTS, ResolutionGovernor } from '../src/render/resolution.js';

/** Feed `governor` animation frames at `fps` for `ms` from `clock.t`; returns the last scale. */
function run(governor, clock, fps, ms, { rendered = true } = {}) {
  const end = clock.t + ms;
  let scale = governor.scale;
  while (clock.t < end) {
    scale = governor.frame(clock.t, rendered);
    clock.t += 1000 / fps;
  }
  return scale;
}

/** An idle window (nothing rendered): the window a phase of the test ends in says nothing. */
const idle = (governor, clock) => run(governor, clock, 60, RESOLUTION_DEFAULTS.windowMs + 20, { rendered: false });

test('a view that keeps its frame rate stays at its base scale', () => {
  const governor = new ResolutionGovernor(0.5);
  const clock = { t: 0 };
  assert.equal(run(governor, clock, 60, 5000), 0.5);
  assert.equal(governor.changes, 0);
});

test('a slow view is lowered one step per slow windows, down to the floor and no further', () => {
  const governor = new ResolutionGovernor(0.5);
  const clock = { t: 0 };
  const { step, windowMs, floor, lowerWindows } = RESOLUTION_DEFAULTS;
  run(governor, clock, 50, (lowerWindows - 1) * windowMs + 1);
  assert.equal(governor.scale, 0.5, 'one slow window is noise');
  run(governor, clock, 50, windowMs);
  assert.ok(Math.abs(governor.scale - 0.5 * step) < 1e-12, `one step: ${governor.scale}`);
  run(governor, clock, 40, 20 * windowMs);
  assert.equal(governor.scale, floor);
});

test('windows with few renders say nothing of the render cost: the scale holds', () => {
  const governor = new ResolutionGovernor(0.5);
  const clock = { t: 0 };
  run(governor, clock, 30, 5000, { rendered: false }); // a slow page with nothing to draw
  assert.equal(governor.scale, 0.5);
  run(governor, clock, 40, 1100);
  idle(governor, clock);
  const lowered = governor.scale;
  assert.ok(lowered < 0.5);
  run(governor, clock, 60, 10_000, { rendered: false }); // fast, but idle: no evidence either way
  assert.equal(governor.scale, lowered);
});

test('a fast view is raised back after several fast windows, never above its base', () => {
  const governor = new ResolutionGovernor(0.5);
  const clock = { t: 0 };
  run(governor, clock, 40, 3000);
  idle(governor, clock);
  assert.ok(governor.scale < 0.4);
  const { raiseWindows, windowMs } = RESOLUTION_DEFAULTS;
  const before = governor.scale;
  run(governor, clock, 60, (raiseWindows - 1) * windowMs);
  assert.equal(governor.scale, before, 'not before raiseWindows fast windows');
  run(governor, clock, 60, 30_000);
  assert.equal(governor.scale, 0.5);
});

test('a scale that lost the frame rate right after a raise is not tried again for a while', () => {
  const { step, windowMs, ceilingMs } = RESOLUTION_DEFAULTS;
  const governor = new ResolutionGovernor(0.5);
  const clock = { t: 0 };
  run(governor, clock, 30, 2 * windowMs + 1); // two collapses: two steps down
  idle(governor, clock);
  const low = governor.scale;
  // Fast at the lower scale, slow at the one above it: the view finds the boundary.
  const fpsAt = (scale) => (scale > low * 1.01 ? 45 : 60);
  const visited = new Set();
  const end = clock.t + ceilingMs - 4 * windowMs;
  while (clock.t < end) {
    run(governor, clock, fpsAt(governor.scale), 100);
    visited.add(governor.scale.toFixed(4));
  }
  assert.deepEqual([...visited].sort(), [low.toFixed(4), (low / step).toFixed(4)].sort());
  const changes = governor.changes;
  assert.ok(changes <= 4, `one probe of the scale above in ${ceilingMs} ms, not a flip-flop: ${changes} changes`);
});

test('a view can start below its base, and is raised from there when fast', () => {
  const governor = new ResolutionGovernor(0.5, { initial: 0.35 });
  assert.equal(governor.scale, 0.35);
  assert.equal(new ResolutionGovernor(0.5, { initial: 2 }).scale, 0.5, 'never above the base');
  run(governor, { t: 0 }, 60, 30_000);
  assert.equal(governor.scale, 0.5);
});

test('reset starts again from a new base', () => {
  const governor = new ResolutionGovernor(0.5);
  const clock = { t: 0 };
  run(governor, clock, 40, 3000);
  governor.reset(1);
  assert.equal(governor.scale, 1);
  assert.equal(governor.base, 1);
});
