// frames.js: binary welcome, snapshot and delta (SPEC §8).
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import { test } from 'node:test';

import {
  ERRORS,
  ProtocolError,
  applyFrame,
  boxAround,
  decodeBinary,
  encodeDelta,
  encodeSnapshot,
} from '../wire/index.js';

function rng(seed) {
  let s = seed >>> 0;
  return () => {
    s = (s * 1664525 + 1013904223) >>> 0;
    return s / 2 ** 32;
  };
}

test('delta round trip: views of the bytes, u16 indices when N ≤ 65536', () => {
  const index = Uint32Array.from([2, 9, 13499]);
  const position = Float32Array.from([1, 2, 3, 4, 5, 6, 7, 8, 9.5]);
  const bytes = encodeDelta(3, 2, 10, 0.5, index, position, { nodeTotal: 13500 });
  assert.equal(bytes.length, 40 + 6 + 2 + 36);
  const frame = decodeBinary(bytes.buffer);
  assert.ok(frame.nodeIndex instanceof Uint16Array);
  assert.equal(frame.nodePosition.buffer, bytes.buffer); // no copy
  assert.deepEqual(Array.from(frame.nodeIndex), Array.from(index));
  assert.deepEqual(frame.nodePosition, position);
});

test('quantised error within step/2 plus float32 rounding (SPEC §8.4)', () => {
  const r = rng(3);
  const k = 891;
  const position = new Float32Array(k * 3).map(() => r() * 0.3 - 0.1);
  const index = Uint32Array.from({ length: k }, (_, j) => j * 15);
  const box = boxAround(position, 0.01);
  const bytes = encodeDelta(5, 4, 0, 0, index, position, { nodeTotal: 13500, box });
  assert.ok(bytes.length < 10000);
  assert.equal(bytes.length, 64 + 2 * k + 2 + 6 * k);
  const frame = decodeBinary(bytes);
  for (let i = 0; i < position.length; i++) {
    const x = frame.nodePosition[i];
    const ulp = 2 ** (Math.floor(Math.log2(Math.abs(x) || 2 ** -149)) - 23);
    assert.ok(Math.abs(x - position[i]) <= box.step[i % 3] / 2 + ulp / 2, `${i}: ${x} vs ${position[i]}`);
  }
});

test('misaligned input is copied, not misread', () => {
  const bytes = encodeSnapshot(1, 0, 0, Float32Array.from([1, 2, 3]));
  const shifted = new Uint8Array(bytes.length + 1);
  shifted.set(bytes, 1);
  const frame = decodeBinary(shifted.subarray(1));
  assert.deepEqual(Array.from(frame.nodePosition), [1, 2, 3]);
});

test('applyFrame writes snapshots, deltas and displacements into a flat buffer', () => {
  const state = new Float32Array(9);
  applyFrame(decodeBinary(encodeSnapshot(1, 0, 0, Float32Array.from([1, 1, 1, 2, 2, 2, 3, 3, 3]))), state);
  assert.deepEqual(Array.from(state), [1, 1, 1, 2, 2, 2, 3, 3, 3]);
  applyFrame(decodeBinary(encodeDelta(2, 1, 0, 0, [1], [5, 6, 7], { nodeTotal: 3 })), state);
  assert.deepEqual(Array.from(state), [1, 1, 1, 5, 6, 7, 3, 3, 3]);
  const rest = new Float32Array(9).fill(10);
  applyFrame(decodeBinary(encodeDelta(3, 2, 0, 0, [2], [1, 2, 3], { nodeTotal: 3, displacement: true })), state, rest);
  assert.deepEqual(Array.from(state.subarray(6)), [11, 12, 13]);
});

test('encoders check their input', () => {
  const code = (fn) => {
    try {
      fn();
    } catch (e) {
      return e.code;
    }
    return null;
  };
  assert.equal(
    code(() => encodeDelta(2, 1, 0, 0, [3, 1], new Float32Array(6), { nodeTotal: 5 })),
    'bad_order',
  );
  assert.equal(
    code(() => encodeDelta(2, 1, 0, 0, [5], new Float32Array(3), { nodeTotal: 5 })),
    'index_out_of_range',
  );
  assert.equal(
    code(() => encodeDelta(2, 2, 0, 0, [1], new Float32Array(3), { nodeTotal: 5 })),
    'bad_sequence',
  );
  assert.equal(
    code(() => encodeSnapshot(1, 0, 0, [NaN, 0, 0])),
    'not_finite',
  );
  assert.equal(
    code(() => encodeSnapshot(1, 0, 0, [1, 1, 1], { box: { minimum: [0, 0, 0], step: [1e-6, 1, 1] } })),
    'bad_value',
  );
});

const VALID = JSON.parse(readFileSync(new URL('../../vectors/binary.json', import.meta.url), 'utf8')).valid.map(
  (v) => new Uint8Array(Buffer.from(v.hex, 'hex')),
);

test('random and corrupted bytes raise only ProtocolError', () => {
  const r = rng(4);
  const check = (bytes) => {
    try {
      decodeBinary(bytes);
    } catch (error) {
      assert.ok(error instanceof ProtocolError, String(error));
      assert.ok(Object.hasOwn(ERRORS, error.code));
    }
  };
  for (let i = 0; i < 3000; i++) {
    check(new Uint8Array(Math.floor(r() * 120)).map(() => Math.floor(r() * 256)));
    const frame = VALID[Math.floor(r() * VALID.length)].slice();
    for (let j = 0; j < 1 + Math.floor(r() * 4); j++) frame[Math.floor(r() * frame.length)] = Math.floor(r() * 256);
    check(r() < 0.5 ? frame : frame.subarray(0, Math.floor(r() * frame.length)));
  }
});
