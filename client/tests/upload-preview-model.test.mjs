// dashboard/upload-preview-model.js: the server's preview of a mesh as the form's lines.
import assert from 'node:assert/strict';
import { test } from 'node:test';
import { massText, previewLines, sizeText, unitsText, uploadFields } from '../src/dashboard/upload-preview-model.js';

const PREVIEW = {
  file: 'liver.obj',
  units: 'cm',
  units_source: 'guessed from its size',
  size_mm: [252.4, 163.04, 8.25],
  kind: 'solid',
  nodes: 1234,
  tetrahedra: 5678,
  surface_triangles: 2000,
  springs: 9000,
  mass_kg: 0.94,
  fixed: 'bottom',
  fixed_nodes: 120,
  closed: null,
  stable_step_ms: 0.4,
  substeps: 3,
  changes: [],
  hints: [],
};

test('the unit says how it was decided', () => {
  assert.equal(unitsText('cm', 'guessed from its size'), 'cm (guessed from its size)');
  assert.equal(unitsText('mm', 'file header'), "mm (from the file's header)");
  assert.equal(unitsText('m', 'argument'), 'm (as chosen)');
});

test('sizes in mm and masses in g or kg read at a glance', () => {
  assert.equal(sizeText([252.4, 163.04, 8.25]), '252 × 163 × 8.25 mm');
  assert.equal(sizeText([1604.4, 90, 110]), '1604 × 90 × 110 mm');
  assert.equal(massText(0.94), '0.94 kg');
  assert.equal(massText(240.2), '240 kg');
  assert.equal(massText(0.0031), '3.1 g');
});

test("a solid's lines, in the form's order, with its substeps", () => {
  const lines = previewLines(PREVIEW);
  assert.deepEqual(
    lines.map((l) => l.key),
    ['units', 'size', 'counts', 'mass', 'kind', 'fixed', 'step'],
  );
  assert.equal(lines[2].text, '1,234 nodes, 5,678 tetrahedra, 2,000 surface triangles');
  assert.equal(lines[5].text, 'at its bottom (120 nodes fixed)');
  assert.equal(lines[6].text, '3 substeps per 1 ms tick');
});

test('a hollow open wall attached nowhere says so; one substep is not a line', () => {
  const lines = previewLines({
    ...PREVIEW,
    kind: 'hollow',
    tetrahedra: null,
    closed: false,
    fixed: 'none',
    substeps: 1,
  });
  const text = Object.fromEntries(lines.map((l) => [l.key, l.text]));
  assert.equal(text.counts, '1,234 nodes, 2,000 surface triangles');
  assert.equal(text.kind, 'hollow wall (open surface)');
  assert.equal(text.fixed, 'nowhere (it can be pulled away)');
  assert.equal(text.step, undefined);
});

test('the form sends solid at the bottom by default', () => {
  assert.deepEqual(uploadFields(), { units: '', build: 'solid', fixed: 'bottom' });
});
