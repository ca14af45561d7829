// The trainee page in headless Chromium against a real server: it loads and renders the organ
// lit and shaded, a mouse drag changes the server's tissue and the page's vertex positions,
// and a dropped connection comes back by itself and resumes as the same user.
import assert from 'node:assert/strict';
import { after, before, test } from 'node:test';
import { ADMIN, createRoom, dragNode, invite, launchBrowser, roomInfo, screenshot, startServer, topNode, until } from './harness.mjs';

let server;
let browser;
let room;
let page;

before(async () => {
  server = await startServer();
  browser = await launchBrowser();
  room = await createRoom(server, { phantom: 'paper-box' });
  page = await browser.page();
});

after(async () => {
  await browser?.close();
  await server?.stop();
});

test('the page loads, joins and renders the organ lit and shaded', async () => {
  await page.goto((await invite(server, room.room, 'trainee', 'Ana')).link);
  const figures = await until(page, () => {
    const f = window.__softroom?.figures();
    return f && f.state === 'live' && f.framesApplied >= 2 && f.renders >= 2 && f;
  });
  assert.equal(figures.nodeTotal, 13500);
  assert.equal(figures.triangles, 6612);
  // The organ's middle is tissue-coloured and shaded: the top and a side differ in brightness.
  const top = await topNode(page);
  const at = await page.evaluate((i) => window.__softroom.screenOf(i), top);
  const centre = await page.evaluate(({ x, y }) => window.__softroom.pixelAt(x, y), at);
  const background = await page.evaluate(() => window.__softroom.pixelAt(3, 3));
  // The paper box is drawn in its neutral beige (the organs' colours: tests/e2e/look.test.mjs).
  assert.equal(await page.evaluate(() => window.__softroom.look().organKind), 'box');
  assert.ok(centre[0] >= centre[2] && centre[1] >= centre[2], `the box is a warm neutral, got ${centre}`);
  assert.notDeepEqual(centre.slice(0, 3), background.slice(0, 3));
  const side = await page.evaluate(() => {
    const t = window.__softroom.session.tissue;
    let best = 0;
    for (let i = 0; i < t.nodeTotal; i++) if (t.surfaceNode[i] && t.restPosition[3 * i + 2] > t.restPosition[3 * best + 2] + 1e-9) best = i;
    return best; // a node on the +z face
  });
  const sideAt = await page.evaluate((i) => window.__softroom.screenOf(i), side);
  const sidePixel = await page.evaluate(({ x, y }) => window.__softroom.pixelAt(x, y - 20), sideAt);
  const brightness = (p) => p[0] + p[1] + p[2];
  assert.ok(Math.abs(brightness(centre) - brightness(sidePixel)) > 15, `lit faces differ: ${centre} vs ${sidePixel}`);
  assert.match(await page.textContent('#hud'), /live/);
  await screenshot(page, 'trainee-loaded');
});

test('a mouse drag pulls the server’s tissue and moves the page’s vertices', async () => {
  const node = await topNode(page);
  const rest = await page.evaluate((i) => window.__softroom.vertex(i), node);
  await dragNode(page, node, 40, -90, { release: false });
  const moved = await until(page, ([i, r]) => {
    const v = window.__softroom.vertex(i);
    const d = Math.hypot(v[0] - r[0], v[1] - r[1], v[2] - r[2]);
    return d > 0.004 && { v, d };
  }, [node, rest]);
  console.log(`grabbed node ${node}: moved ${(moved.d * 1000).toFixed(2)} mm on the page`);
  // The server holds the grab on that node and is simulating a region around it.
  const info = await roomInfo(server, room.room);
  const ana = info.users.find((u) => u.name === 'Ana');
  assert.equal(ana.grab_node, node);
  assert.ok(info.figures.active_nodes > 0, 'the server propagates the force');
  const force = await until(page, () => {
    const me = window.__softroom.users().find((u) => u.user === window.__softroom.self);
    return me?.force && Math.hypot(...me.force);
  });
  assert.ok(force > 0);
  assert.match(await page.textContent('#hud'), /force \d+\.\d+ N/);
  assert.match(await page.textContent('#hud'), new RegExp(`holding node ${node}`));
  await screenshot(page, 'trainee-dragging');
  await page.mouse.up();
  await until(page, () => window.__softroom.users().every((u) => u.grab === null));
  // The HUD's last notice no longer says the node is held.
  await until(page, () => !/holding node/.test(document.querySelector('#hud').textContent));
  const released = await roomInfo(server, room.room);
  assert.equal(released.users.find((u) => u.name === 'Ana').grab_node, null);
  // Let go, the tissue springs back towards rest (displacements shrink).
  await until(page, ([i, r]) => {
    const v = window.__softroom.vertex(i);
    return Math.hypot(v[0] - r[0], v[1] - r[1], v[2] - r[2]) < 0.002;
  }, [node, rest], 20_000);
});

test('a dropped connection reconnects by itself and resumes as the same user', async () => {
  const self = await page.evaluate(() => window.__softroom.self);
  await page.evaluate(() => window.__softroom.drop());
  await until(page, () => window.__softroom.state !== 'live');
  const figures = await until(page, () => {
    const f = window.__softroom.figures();
    return f.state === 'live' && f.connects === 2 && f.framesApplied > 0 && f;
  });
  assert.equal(figures.connects, 2);
  assert.equal(await page.evaluate(() => window.__softroom.self), self, 'resumed as the same user id');
  const info = await roomInfo(server, room.room);
  assert.equal(info.users.filter((u) => u.name === 'Ana').length, 1);
  assert.match(await page.textContent('#hud'), /resumed/);
});

test('without a link, the form creates a room, shows the links to hand out, and joins it', async () => {
  const form = await browser.page();
  await form.goto(`${server.url}/`);
  await form.waitForSelector('.join-form');
  await form.fill('.join-form input[name=owner]', ADMIN);
  await form.click('[data-action=create]');
  const links = await until(form, () => document.querySelectorAll('.join-form .links a').length === 2
    && [...document.querySelectorAll('.join-form .links a')].map((a) => a.href));
  assert.match(links[0], /\/#room=[^&]+&class=/);
  assert.match(links[1], /\/dashboard\/#room=[^&]+&credentials=/);
  await screenshot(form, 'trainee-join-form');
  await form.fill('.join-form input[name=name]', 'Cy');
  await form.click('.join-form button[type=submit]');
  const figures = await until(form, () => {
    const f = window.__softroom?.figures();
    return f && f.state === 'live' && f.renders > 0 && f;
  });
  assert.equal(figures.nodeTotal, 13500);
  await form.close();
});

test('the form makes a room on a mesh file the user brings, attached by its bottom', async () => {
  const form = await browser.page();
  await form.goto(`${server.url}/`);
  await form.waitForSelector('.join-form');
  // A closed cube surface, 2 units a side, in centimetres: a hollow organ of 8 nodes.
  const cube = ['v 0 0 0', 'v 2 0 0', 'v 2 2 0', 'v 0 2 0', 'v 0 0 2', 'v 2 0 2', 'v 2 2 2', 'v 0 2 2',
    'f 1 3 2', 'f 1 4 3', 'f 5 6 7', 'f 5 7 8', 'f 1 2 6', 'f 1 6 5', 'f 2 3 7', 'f 2 7 6',
    'f 3 4 8', 'f 3 8 7', 'f 4 1 5', 'f 4 5 8'].join('\n');
  await form.fill('.join-form input[name=owner]', ADMIN);
  await form.click('[data-action=upload]');
  await until(form, () => /choose a mesh file/.test(document.querySelector('.join-form .error').textContent));
  await form.setInputFiles('.join-form input[name=mesh]', { name: 'my cube.obj', mimeType: 'text/plain', buffer: Buffer.from(cube) });
  await form.selectOption('.join-form select[name=units]', 'cm');
  await form.selectOption('.join-form select[name=build]', 'hollow');
  await form.click('[data-action=upload]');
  const links = await until(form, () => document.querySelectorAll('.join-form .links a').length === 2
    && [...document.querySelectorAll('.join-form .links a')].map((a) => a.href));
  const roomId = new URLSearchParams(new URL(links[0]).hash.slice(1)).get('room');
  const info = await roomInfo(server, roomId);
  assert.equal(info.source.name, 'my_cube.obj');
  assert.equal(info.source.units, 'cm');
  assert.equal(info.source.fixed_nodes, 4); // its bottom face
  assert.equal(info.source.kind, 'hollow');
  await form.click('.join-form button[type=submit]');
  const figures = await until(form, () => {
    const f = window.__softroom?.figures();
    return f && f.state === 'live' && f.renders > 0 && f;
  });
  assert.equal(figures.nodeTotal, 8);
  await screenshot(form, 'trainee-uploaded-mesh');
  await form.close();
});
