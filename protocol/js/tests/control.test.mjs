// control.js and schema.js: canonical text, checks, seq echo (SPEC §4, §5).
import assert from 'node:assert/strict';
import { test } from 'node:test';

import { ProtocolError, decodeControl, encodeControl, ERRORS } from '../wire/index.js';

function codeOf(fn) {
  try {
    fn();
  } catch (error) {
    if (!(error instanceof ProtocolError)) throw error;
    return error.code;
  }
  return null;
}

test('round trip keeps the canonical order whatever the input order', () => {
  const text = encodeControl({ node: 7, seq: 3, type: 'grab' });
  assert.equal(text, '{"type":"grab","seq":3,"node":7}');
  assert.deepEqual(decodeControl(text), { type: 'grab', seq: 3, node: 7 });
});

test('undefined optional fields are absent', () => {
  assert.equal(
    encodeControl({ type: 'remove_user', seq: 1, user: 2, reason: undefined }),
    '{"type":"remove_user","seq":1,"user":2}',
  );
});

test('errors carry the seq of the request', () => {
  assert.throws(
    () => decodeControl('{"type":"drag","seq":41,"target_m":[0,0,"x"]}'),
    (e) => e instanceof ProtocolError && e.code === 'bad_type' && e.seq === 41,
  );
});

test('encode checks like decode', () => {
  assert.equal(
    codeOf(() => encodeControl({ type: 'drag', seq: 1, target_m: [0, NaN, 0] })),
    'not_finite',
  );
  assert.equal(
    codeOf(() => encodeControl({ type: 'push', seq: 1, force_n: [1000, 1, 0] })),
    'bad_value',
  );
  assert.equal(
    codeOf(() => encodeControl({ type: 'grab', seq: 1 })),
    'bad_value',
  );
  assert.equal(
    codeOf(() => encodeControl({ type: 'welcome', seq: 1 })),
    'unknown_type',
  );
  assert.equal(
    codeOf(() => encodeControl({ type: 'constructor', seq: 1 })),
    'unknown_type',
  );
});

test('prototype keys are not message types or fields', () => {
  assert.equal(
    codeOf(() => decodeControl('{"type":"__proto__","seq":1}')),
    'unknown_type',
  );
  assert.equal(
    codeOf(() => decodeControl('{"type":"toString","seq":1}')),
    'unknown_type',
  );
  assert.equal(
    codeOf(() => decodeControl('{"type":"release","seq":1,"__proto__":{}}')),
    'unknown_field',
  );
});

// A small deterministic generator (no dependencies): random text and mutated messages.
function rng(seed) {
  let s = seed >>> 0;
  return () => {
    s = (s * 1664525 + 1013904223) >>> 0;
    return s / 2 ** 32;
  };
}

test('random text raises only ProtocolError', () => {
  const r = rng(1);
  const alphabet = '{}[]":,0123456789.eE+-tnfalsrueyp_ \\u\n\u00e9\ud800';
  for (let i = 0; i < 3000; i++) {
    let text = '';
    const n = Math.floor(r() * 60);
    for (let j = 0; j < n; j++) text += alphabet[Math.floor(r() * alphabet.length)];
    const code = codeOf(() => decodeControl(text));
    assert.ok(code === null || Object.hasOwn(ERRORS, code));
  }
});

test('mutated messages raise only ProtocolError', () => {
  const r = rng(2);
  const base = { type: 'join', seq: 1, room: 'r', role: 'trainee', credentials: '', protocol: 1, client: 'A' };
  const junk = [null, true, -1, 1.5, Infinity, 'x', [], [1, 2, 3], {}, { a: 1 }, 2 ** 40];
  for (let i = 0; i < 2000; i++) {
    const keys = Object.keys(base);
    const mutated = { ...base, [keys[Math.floor(r() * keys.length)]]: junk[Math.floor(r() * junk.length)] };
    const code = codeOf(() => decodeControl(JSON.stringify(mutated)));
    assert.ok(code === null || Object.hasOwn(ERRORS, code));
  }
});
