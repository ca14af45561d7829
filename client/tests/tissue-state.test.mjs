// TissueState: snapshots and deltas applied in place (SPEC §1.6, §8.3), local normals.
import assert from 'node:assert/strict';
import { test } from 'node:test';
import { boxAround, decodeBinary, encodeDelta, encodeSnapshot, encodeWelcome } from '../../protocol/js/wire/index.js';
import { computeNormals } from '../src/state/surface.js';
import { TissueState } from '../src/state/tissue-state.js';
import { grid, welcomeMessage } from './fixtures.mjs';

function state(nx = 6, nz = 5) {
  const { rest, triangle } = grid(nx, nz);
  const frame = decodeBinary(encodeWelcome(welcomeMessage(), rest, triangle));
  return { tissue: new TissueState(frame), rest, triangle };
}

test('the position array starts at rest and the normals face up', () => {
  const { tissue, rest } = state();
  assert.deepEqual(Array.from(tissue.position), Array.from(rest));
  for (let i = 0; i < tissue.nodeTotal; i++) assert.ok(Math.abs(tissue.normal[3 * i + 1] - 1) < 1e-6);
});

test('a delta before any snapshot is ignored', () => {
  const { tissue } = state();
  const delta = decodeBinary(
    encodeDelta(2, 1, 10, 0.01, [3], [0, 0.1, 0], { nodeTotal: tissue.nodeTotal, displacement: true }),
  );
  assert.equal(tissue.apply(delta), null);
  assert.equal(tissue.frameSeq, 0);
});

test('a displacement delta writes the moved nodes in place, the same array, and marks the range', () => {
  const { tissue, rest } = state();
  const array = tissue.position;
  const zeros = new Float32Array(rest.length);
  tissue.apply(decodeBinary(encodeSnapshot(1, 5, 0.005, zeros, { displacement: true })));
  assert.deepEqual(tissue.takeMovedRange(), [0, tissue.nodeTotal - 1]);
  const result = tissue.apply(
    decodeBinary(
      encodeDelta(2, 1, 10, 0.01, [7, 8], [0, 0.01, 0, 0.001, 0.02, 0], {
        nodeTotal: tissue.nodeTotal,
        displacement: true,
      }),
    ),
  );
  assert.equal(result.nodes, 2);
  assert.ok(result.normals >= 2);
  assert.equal(tissue.position, array); // no new buffer: the three.js attribute stays the same
  assert.ok(Math.abs(tissue.position[3 * 7 + 1] - (rest[3 * 7 + 1] + 0.01)) < 1e-7);
  assert.ok(Math.abs(tissue.position[3 * 8] - (rest[3 * 8] + 0.001)) < 1e-7);
  assert.equal(tissue.position[3 * 9 + 1], rest[3 * 9 + 1]);
  const [low, high] = tissue.takeMovedRange();
  assert.ok(low <= 7 && high >= 8);
  assert.equal(tissue.takeMovedRange(), null);
  assert.equal(tissue.frameSeq, 2);
  assert.equal(tissue.tick, 10);
});

test('quantised positions land within half a step', () => {
  const { tissue, rest } = state();
  const moved = Float32Array.from(rest, (v, i) => v + (i % 3 === 1 ? 0.003 : 0));
  const box = boxAround(moved, 0.01);
  tissue.apply(decodeBinary(encodeSnapshot(1, 0, 0, moved, { box })));
  for (let i = 0; i < moved.length; i++) {
    assert.ok(Math.abs(tissue.position[i] - moved[i]) <= box.step[i % 3] / 2 + 1e-7);
  }
});

test('local normals after a delta equal a whole-surface recomputation', () => {
  const { tissue, triangle } = state(8, 7);
  const zeros = new Float32Array(tissue.position.length);
  tissue.apply(decodeBinary(encodeSnapshot(1, 0, 0, zeros, { displacement: true })));
  const nodes = [10, 11, 19, 27];
  const values = nodes.flatMap((_n, j) => [0.002 * j, 0.01 + 0.003 * j, -0.001]);
  tissue.apply(
    decodeBinary(encodeDelta(2, 1, 1, 0.001, nodes, values, { nodeTotal: tissue.nodeTotal, displacement: true })),
  );
  const expected = new Float32Array(tissue.position.length);
  computeNormals(triangle, tissue.position, expected);
  for (let i = 0; i < expected.length; i++) assert.ok(Math.abs(expected[i] - tissue.normal[i]) < 1e-5, `normal ${i}`);
  assert.ok(tissue.normal[3 * 10 + 1] < 0.999); // it did tilt
});

test('an empty delta (heartbeat) advances the clock and marks nothing', () => {
  const { tissue } = state();
  tissue.apply(decodeBinary(encodeSnapshot(1, 0, 0, new Float32Array(tissue.position.length), { displacement: true })));
  tissue.takeMovedRange();
  const version = tissue.version;
  const result = tissue.apply(
    decodeBinary(encodeDelta(2, 1, 40, 0.04, [], [], { nodeTotal: tissue.nodeTotal, displacement: true })),
  );
  assert.deepEqual(result, { nodes: 0, normals: 0 });
  assert.equal(tissue.tick, 40);
  assert.equal(tissue.takeMovedRange(), null);
  assert.equal(tissue.version, version);
});

test('resetSequence waits for the next connection’s snapshot', () => {
  const { tissue } = state();
  tissue.apply(decodeBinary(encodeSnapshot(5, 0, 0, new Float32Array(tissue.position.length), { displacement: true })));
  tissue.resetSequence();
  const delta = decodeBinary(
    encodeDelta(2, 1, 1, 0, [0], [0, 1e-3, 0], { nodeTotal: tissue.nodeTotal, displacement: true }),
  );
  assert.equal(tissue.apply(delta), null);
});

test('a flat sheet is open, a tetrahedron is closed', async () => {
  const { isClosed } = await import('../src/state/surface.js');
  assert.equal(isClosed(grid(3, 3).triangle), false);
  assert.equal(isClosed(Uint32Array.from([0, 2, 1, 0, 1, 3, 1, 2, 3, 0, 3, 2])), true);
});
