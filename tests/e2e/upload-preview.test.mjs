// The upload preview (issue 20, item 1): on the dashboard's "New room" form, a mesh file is read
// by the server before any room is made; the form shows the unit it guessed and how, the size
// in mm, the counts, the mass, solid or hollow, the attachment, what was done and the hints,
// with a thumbnail; changing the unit or solid/hollow asks again; the room is then made as
// previewed. A file the loader refuses says why. Screenshots: test-artifacts/e2e/
// dashboard-upload-preview.png, dashboard-upload-cm.png, dashboard-upload-refused.png.
import assert from 'node:assert/strict';
import { after, before, test } from 'node:test';
import { ADMIN, launchBrowser, roomInfo, screenshot, startServer, until } from './harness.mjs';

const FORM = '[data-form=new-room]';
const UPLOAD = `${FORM} [data-k=upload]`;
let server;
let browser;
let dash;
const pageErrors = [];

/** A closed ellipsoid surface with semi-axes `axes` (file units, y up), outward, as OBJ text. */
function ellipsoidObj([a, b, c], rings = 10, segments = 20) {
  const lines = [`v 0 ${b} 0`];
  for (let i = 1; i < rings; i++) {
    const theta = (Math.PI * i) / rings;
    for (let j = 0; j < segments; j++) {
      const phi = (2 * Math.PI * j) / segments;
      const at = [a * Math.sin(theta) * Math.cos(phi), b * Math.cos(theta), c * Math.sin(theta) * Math.sin(phi)];
      lines.push(`v ${at.map((x) => x.toFixed(4)).join(' ')}`);
    }
  }
  lines.push(`v 0 ${-b} 0`);
  const ring = (i, j) => 2 + (i - 1) * segments + (j % segments); // OBJ indices from 1
  const bottom = 2 + (rings - 1) * segments;
  for (let j = 0; j < segments; j++) {
    lines.push(`f 1 ${ring(1, j + 1)} ${ring(1, j)}`);
    for (let i = 1; i < rings - 1; i++) {
      lines.push(`f ${ring(i, j)} ${ring(i, j + 1)} ${ring(i + 1, j + 1)}`);
      lines.push(`f ${ring(i, j)} ${ring(i + 1, j + 1)} ${ring(i + 1, j)}`);
    }
    lines.push(`f ${bottom} ${ring(rings - 1, j)} ${ring(rings - 1, j + 1)}`);
  }
  return `${lines.join('\n')}\n`;
}

before(async () => {
  server = await startServer();
  browser = await launchBrowser();
  dash = await browser.page({ width: 1280, height: 800 });
  dash.on('pageerror', (e) => pageErrors.push(e.message));
  await dash.goto(`${server.url}/dashboard/#credentials=${ADMIN}`);
  await until(dash, () => document.querySelector('[data-form=new-room] select[name=phantom]').options.length > 0);
  await dash.click('[data-k=new-room] summary');
});

after(async () => {
  await browser?.close();
  await server?.stop();
});

/** The preview's lines by key, once the form shows an answer to the latest question. */
async function previewed(state = 'ok') {
  await until(dash, ([sel, s]) => document.querySelector(sel)?.dataset.preview === s, [UPLOAD, state], 60_000);
  return dash.evaluate((sel) => {
    const lines = Object.fromEntries(
      [...document.querySelectorAll(`${sel} [data-line]`)].map((e) => [e.dataset.line, e.querySelector('dd').textContent]),
    );
    const texts = (k) => [...document.querySelectorAll(`${sel} [data-k=${k}] li`)].map((e) => e.textContent);
    return { lines, changes: texts('preview-changes'), hints: texts('preview-hints'), title: document.querySelector(`${sel} [data-k=preview-title]`).textContent };
  }, UPLOAD);
}

test('a mesh file in mm without units: the form says the unit was guessed, the size, mass and a solid fill', async () => {
  const obj = ellipsoidObj([80, 45, 55]); // 160 × 90 × 110 mm, no unit in the file
  await dash.setInputFiles(`${FORM} input[name=mesh]`, { name: 'phantom-liver.obj', mimeType: 'text/plain', buffer: Buffer.from(obj) });
  const seen = await previewed();
  assert.equal(seen.lines.units, 'mm (guessed from its size)');
  assert.equal(seen.lines.size, '160 × 90 × 110 mm');
  assert.equal(seen.lines.kind, 'solid');
  assert.match(seen.lines.counts, /^\d[\d,]* nodes, [\d,]+ tetrahedra, 360 surface triangles$/);
  assert.match(seen.lines.mass, /^0\.\d+ kg$/); // about 4/3·π·8·4.5·5.5 cm³ of tissue
  assert.match(seen.lines.fixed, /^at its bottom \(\d+ nodes fixed\)$/);
  assert.match(seen.changes[0], /filled with tetrahedra/);
  assert.deepEqual(seen.hints, []);
  assert.equal(await dash.isVisible(`${UPLOAD} canvas.mesh-thumbnail`), true);
  const drawn = await dash.evaluate((sel) => {
    const canvas = document.querySelector(`${sel} canvas.mesh-thumbnail`);
    const copy = document.createElement('canvas');
    copy.width = canvas.width;
    copy.height = canvas.height;
    const context = copy.getContext('2d');
    context.drawImage(canvas, 0, 0);
    const { data } = context.getImageData(copy.width / 2, copy.height / 2, 1, 1);
    return [data[0], data[1], data[2]];
  }, UPLOAD);
  assert.ok(drawn[0] > drawn[2] + 40, `the organ's colour at the thumbnail's middle, not the background: ${drawn}`);
  await screenshot(dash, 'dashboard-upload-preview');
});

test('choosing cm or hollow asks again: the size and hints follow', async () => {
  await dash.selectOption(`${FORM} select[name=units]`, 'cm');
  await until(dash, (sel) => /cm \(as chosen\)/.test(document.querySelector(`${sel} [data-line=units]`)?.textContent ?? ''), UPLOAD, 60_000);
  const cm = await previewed();
  assert.equal(cm.lines.size, '1600 × 900 × 1100 mm');
  assert.ok(cm.hints.some((h) => /1600 mm across, unlike an organ/.test(h)), cm.hints.join('|'));
  await screenshot(dash, 'dashboard-upload-cm');
  await dash.selectOption(`${FORM} select[name=units]`, '');
  await dash.selectOption(`${FORM} select[name=build]`, 'hollow');
  await until(dash, (sel) => /hollow/.test(document.querySelector(`${sel} [data-line=kind]`)?.textContent ?? ''), UPLOAD, 60_000);
  const hollow = await previewed();
  assert.equal(hollow.lines.kind, 'hollow wall (closed)');
  assert.equal(hollow.lines.units, 'mm (guessed from its size)');
  assert.deepEqual(hollow.changes, []);
  await dash.selectOption(`${FORM} select[name=build]`, 'solid');
  await until(dash, (sel) => document.querySelector(`${sel} [data-line=kind] dd`)?.textContent === 'solid', UPLOAD, 60_000);
});

test('the room is made as previewed, and the form is empty again', async () => {
  await dash.fill(`${FORM} input[name=room]`, 'upload-1');
  await dash.click(`${FORM} [data-act=upload]`);
  await dash.waitForSelector('#rooms li[data-room="upload-1"]', { timeout: 60_000 });
  assert.match(await dash.textContent('#rooms li[data-room="upload-1"] small'), /^phantom-liver\.obj · 0 users/);
  const source = (await roomInfo(server, 'upload-1')).source;
  assert.deepEqual([source.units, source.units_source, source.kind], ['mm', 'guessed from its size', 'solid']);
  assert.ok(Math.abs(Math.max(...source.size_m) - 0.16) < 1e-3);
  assert.equal(await dash.isHidden(`${UPLOAD} [data-k=preview]`), true);
  assert.equal(await dash.textContent('[data-k=new-error]'), '');
});

test('a file the loader refuses says why, and no room is made', async () => {
  await dash.setInputFiles(`${FORM} input[name=mesh]`, { name: 'broken.obj', mimeType: 'text/plain', buffer: Buffer.from('v 0 0 0\nf 1 2 3\n') });
  await previewed('refused');
  const error = await dash.textContent(`${UPLOAD} [data-k=preview-error]`);
  assert.match(error, /^broken\.obj: .*Change a choice above or the file\.$/);
  assert.doesNotMatch(error, /Error:|softroom-upload/);
  assert.equal(await dash.textContent(`${UPLOAD} [data-k=preview-title]`), 'broken.obj: refused');
  assert.equal(await dash.isHidden(`${UPLOAD} [data-k=thumbnail]`), true);
  await screenshot(dash, 'dashboard-upload-refused');
  const listed = await (await fetch(`${server.url}/api/rooms`, { headers: { Authorization: `Bearer ${ADMIN}` } })).json();
  assert.deepEqual(listed.map((r) => r.room), ['upload-1']);
  assert.deepEqual(pageErrors, []);
});
