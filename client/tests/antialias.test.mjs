// antialias.js: which anti-aliasing a page gets.
import assert from 'node:assert/strict';
import { test } from 'node:test';
import { AA_MODES, antialiasMode } from '../src/render/antialias.js';

test('a GPU multisamples, software GL smooths the frame at rest with FXAA', () => {
  assert.equal(antialiasMode('', false), 'msaa');
  assert.equal(antialiasMode('', true), 'fxaa');
});

test('?aa= overrides: 1 multisamples, fxaa smooths at rest, 0 draws neither; others are refused', () => {
  for (const software of [false, true]) {
    assert.equal(antialiasMode('?aa=1', software), 'msaa');
    assert.equal(antialiasMode('?aa=fxaa', software), 'fxaa');
    assert.equal(antialiasMode('?aa=0', software), 'none');
  }
  assert.throws(() => antialiasMode('?aa=smaa', false), /aa=smaa: one of 1, fxaa, 0/);
  assert.deepEqual([...AA_MODES], ['msaa', 'fxaa', 'none']);
});
