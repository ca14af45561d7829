// The JavaScript driver of the shared test vectors (SPEC §10): both directions, every vector.
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import { test } from 'node:test';

import * as wire from '../wire/index.js';

const load = (name) => JSON.parse(readFileSync(new URL(`../../vectors/${name}`, import.meta.url), 'utf8'));
const CONTROL = load('control.json');
const BINARY = load('binary.json');

const hex = (bytes) => Buffer.from(bytes.buffer, bytes.byteOffset, bytes.byteLength).toString('hex');
const unhex = (text) => new Uint8Array(Buffer.from(text, 'hex'));
const f32 = (values) => Array.from(Float32Array.from(values.flat()));

function expectError(fn, code, seq) {
  assert.throws(fn, (error) => {
    assert.ok(error instanceof wire.ProtocolError, `expected ProtocolError, got ${error}`);
    assert.equal(error.code, code);
    if (seq !== undefined) assert.equal(error.seq, seq);
    return true;
  });
}

for (const v of CONTROL.valid) {
  test(`control encode ${v.name}`, () => assert.equal(wire.encodeControl(v.value), v.text));
}
for (const v of [...CONTROL.valid, ...CONTROL.decode_only]) {
  test(`control decode ${v.name}`, () => assert.deepEqual(wire.decodeControl(v.text, v.sender ?? null), v.value));
}
for (const v of CONTROL.invalid) {
  test(`control invalid ${v.name}`, () => {
    const text = v.hex !== undefined ? unhex(v.hex) : v.text;
    expectError(() => wire.decodeControl(text, v.sender), v.error, v.seq);
  });
}

function encode(value) {
  if (value.kind === 'welcome') {
    return wire.encodeWelcome(value.message, value.rest_position.flat(), value.triangle.flat());
  }
  const options = { box: value.box, displacement: value.displacement };
  const position = Float32Array.from(value.node_position.flat());
  if (value.kind === 'snapshot')
    return wire.encodeSnapshot(value.frame_seq, value.tick, value.time_s, position, options);
  return wire.encodeDelta(value.frame_seq, value.base_seq, value.tick, value.time_s, value.node_index, position, {
    ...options,
    nodeTotal: value.node_total,
  });
}

for (const v of BINARY.valid) {
  test(`binary encode ${v.name}`, () => assert.equal(hex(encode(v.value)), v.hex));
  test(`binary decode ${v.name}`, () => {
    const frame = wire.decodeBinary(unhex(v.hex));
    const value = v.value;
    if (value.kind === 'welcome') {
      assert.deepEqual(frame.welcome, value.message);
      assert.deepEqual(Array.from(frame.restPosition), f32(value.rest_position));
      assert.deepEqual(Array.from(frame.triangle), value.triangle.flat());
      return;
    }
    const got = {
      kind: frame.kind,
      frame_seq: frame.frameSeq,
      base_seq: frame.baseSeq,
      tick: frame.tick,
      time_s: frame.timeS,
      node_total: frame.nodeTotal,
      box: frame.box,
      displacement: frame.displacement,
    };
    assert.deepEqual(got, Object.fromEntries(Object.keys(got).map((k) => [k, value[k]])));
    assert.deepEqual(Array.from(frame.nodeIndex), value.node_index);
    assert.ok(frame.nodePosition instanceof Float32Array);
    assert.deepEqual(Array.from(frame.nodePosition), f32(value.decoded_position));
  });
}

for (const v of BINARY.invalid) {
  test(`binary invalid ${v.name}`, () => {
    const head = unhex(v.hex);
    const bytes = new Uint8Array(v.pad_to ?? head.length);
    bytes.set(head);
    expectError(() => wire.decodeBinary(bytes), v.error);
  });
}

test('every message type has a vector', () => {
  const types = new Set([...CONTROL.valid.map((v) => v.value.type), 'welcome']);
  assert.deepEqual([...types].sort(), Object.keys(wire.CODES.messages).sort());
});
