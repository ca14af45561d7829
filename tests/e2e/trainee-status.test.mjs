// What the trainee page says as the room changes around it, in headless Chromium against a real
// server: a wrong link, a pause by the instructor, a grab across a reconnect, a removal and a
// closed room each say what happened (and what to do), the endings lead back to the join form;
// at phone size the HUD leaves the people panel clear; the keyboard grabs and pulls.
import assert from 'node:assert/strict';
import { after, before, test } from 'node:test';
import { ADMIN, createRoom, invite, launchBrowser, screenshot, startServer, topNode, until } from './harness.mjs';

let server;
let browser;
let room;
let dash;
let ana; // at phone size
let bo;

const joined = (page) => until(page, () => {
  const f = window.__softroom?.figures?.();
  return f && f.state === 'live' && f.framesApplied >= 1 && f.renders >= 1;
});
const link = async (name, credentials = null) => credentials
  ? `${server.url}/#room=${room.room}&credentials=${credentials}&name=${name}`
  : (await invite(server, room.room, 'trainee', name)).link;
const ending = (page) => page.evaluate(() => document.querySelector('#ending:not([hidden])')?.dataset.ending ?? null);
const myGrab = (page) => page.evaluate(() => window.__softroom.users().find((u) => u.user === window.__softroom.self)?.grab ?? null);

before(async () => {
  server = await startServer();
  browser = await launchBrowser();
  room = await createRoom(server, { phantom: 'paper-box' });
});

after(async () => {
  await browser?.close();
  await server?.stop();
});

async function backToForm(page) {
  await page.click('#ending [data-action=back]');
  await page.waitForSelector('.join-form input[name=room]');
  return page.evaluate(() => {
    const form = document.querySelector('.join-form');
    return { room: form.room.value, name: form.name.value, credentials: form.credentials.value };
  });
}

test('a wrong link says it was not accepted and what to do, and leads back to the form', async () => {
  const page = await browser.page();
  await page.goto(await link('Cy', 'not-the-credential'));
  await until(page, () => document.querySelector('#ending:not([hidden])')?.dataset.ending);
  assert.equal(await ending(page), 'bad_link');
  const text = await page.textContent('#ending');
  assert.match(text, /This link was not accepted/);
  assert.match(text, /ask your instructor for a new one/);
  assert.equal(await page.evaluate(() => document.activeElement?.dataset.action), 'back'); // keyboard: Enter goes back
  await screenshot(page, 'trainee-bad-link');
  assert.deepEqual(await backToForm(page), { room: room.room, name: 'Cy', credentials: '' });
  await page.close();
});

test('at phone size the HUD does not cover the people panel', async () => {
  ana = await browser.page({ width: 375, height: 667 });
  await ana.goto(await link('Ana'));
  await joined(ana);
  const boxes = await ana.evaluate(() => [document.getElementById('hud'), document.querySelector('.people')]
    .map((e) => e.getBoundingClientRect().toJSON()));
  const [hud, people] = boxes;
  const apart = hud.bottom <= people.top || people.bottom <= hud.top || hud.right <= people.left || people.right <= hud.left;
  assert.ok(apart, `HUD ${JSON.stringify(hud)} and people ${JSON.stringify(people)} overlap`);
  for (const box of boxes) assert.ok(box.left >= 0 && box.right <= 375, 'inside the screen');
  assert.match(await ana.textContent('#hud'), /live/);
  await screenshot(ana, 'trainee-phone');
});

test('the instructor’s pause shows as "paused by the instructor", and live again on resume', async () => {
  dash = await browser.page({ width: 1280, height: 800 });
  await dash.goto((await invite(server, room.room, 'instructor', 'Teacher')).link);
  await until(dash, () => window.__softroom.figures?.().state === 'live' && document.querySelector('button[data-cmd=freeze]'));
  await dash.click('button[data-cmd=freeze]');
  await until(ana, () => document.getElementById('hud').dataset.status === 'paused');
  assert.match(await ana.textContent('#hud'), /paused by the instructor/);
  assert.match(await ana.textContent('#hud'), /grabs wait until the instructor resumes/);
  const node = await topNode(ana);
  const at = await ana.evaluate((i) => window.__softroom.screenOf(i), node);
  await ana.mouse.click(at.x, at.y);
  await until(ana, () => /paused by the instructor: grab again when they resume/.test(window.__softroom.notice()));
  await screenshot(ana, 'trainee-paused');
  await dash.click('button[data-cmd=resume]');
  await until(ana, () => document.getElementById('hud').dataset.status === 'live');
  assert.match(await ana.textContent('.notice'), /resumed/);
});

test('the keyboard reaches the view, grabs with Space, pulls with the arrows, lets go with Space', async () => {
  bo = await browser.page({ width: 1000, height: 700 });
  await bo.goto(await link('Bo'));
  await joined(bo);
  await bo.keyboard.press('Tab');
  const focus = await bo.evaluate(() => ({
    canvas: document.activeElement === window.__softroom.viewport.canvas,
    outline: getComputedStyle(document.activeElement).outlineStyle,
  }));
  assert.deepEqual(focus, { canvas: true, outline: 'solid' });
  await bo.keyboard.press('Space');
  await until(bo, () => window.__softroom.users().find((u) => u.user === window.__softroom.self)?.grab != null);
  for (let i = 0; i < 4; i++) await bo.keyboard.press('Shift+ArrowUp');
  const level = await until(bo, () => {
    const g = document.querySelector('.gauge');
    return g.dataset.level !== 'none' && Number(g.querySelector('[data-g=value]').textContent) > 0 && g.dataset.level;
  });
  assert.ok(['ok', 'warning', 'over'].includes(level));
  await screenshot(bo, 'trainee-keyboard-grab');
  // The room's limits (issue 19) replace the marks: under tiny ones the same pull is over.
  await bo.evaluate(() => window.__softroom.hud.gauge.setLimits({ warningN: 0.001, damageN: 0.002 }));
  assert.equal(await bo.evaluate(() => document.querySelector('.gauge').dataset.level), 'over');
  assert.match(await bo.textContent('.gauge'), /over the limit/);
  await screenshot(bo, 'trainee-gauge-over');
  await bo.evaluate(() => window.__softroom.hud.gauge.setLimits());
  await bo.keyboard.press('Space');
  await until(bo, () => window.__softroom.users().find((u) => u.user === window.__softroom.self)?.grab === null);
  // A force sent before the release may still come after it: the gauge clears on the next send.
  await until(bo, () => document.querySelector('.gauge').dataset.level === 'none');
});

test('a grab held across a reconnect is taken again; let go while away, the page says it was lost', async () => {
  const node = await topNode(bo, 0.2, 0.2);
  const at = await bo.evaluate((i) => window.__softroom.screenOf(i), node);
  await bo.mouse.move(at.x, at.y);
  await bo.mouse.down();
  const held = await until(bo, () => window.__softroom.users().find((u) => u.user === window.__softroom.self)?.grab ?? false);
  await bo.evaluate(() => window.__softroom.drop());
  await until(bo, () => window.__softroom.figures().connects === 2 && /holding the organ again/.test(window.__softroom.notice()));
  assert.equal(await myGrab(bo), held);
  // Dropped, and the button let go before the page is back: the grab cannot be taken again.
  await bo.evaluate(() => {
    const { controls, viewport } = window.__softroom;
    const pointerId = controls.active.pointerId;
    window.__softroom.drop();
    viewport.canvas.dispatchEvent(new PointerEvent('pointerup', { pointerId, button: 0, bubbles: true }));
  });
  await until(bo, () => window.__softroom.figures().connects === 3 && window.__softroom.state === 'live');
  assert.match(await bo.evaluate(() => window.__softroom.notice()), /your grab was lost while the connection was down/);
  assert.equal(await myGrab(bo), null);
  await bo.mouse.up();
});

test('removed by the instructor: the page says so and leads back to the form', async () => {
  const anaId = await ana.evaluate(() => window.__softroom.self);
  await until(dash, (id) => document.querySelector(`button[data-act=remove_user][data-user="${id}"]`), anaId);
  await dash.click(`button[data-act=remove_user][data-user="${anaId}"]`);
  assert.match(await dash.textContent('dialog.confirm[open]'), /Remove Ana from the room\?/);
  await dash.click('dialog.confirm [data-confirm=yes]');
  await until(ana, () => document.querySelector('#ending:not([hidden])')?.dataset.ending === 'removed');
  const text = await ana.textContent('#ending');
  assert.match(text, /The instructor removed you from the room/);
  assert.match(text, /Ask the instructor before you join again/);
  await screenshot(ana, 'trainee-removed');
  assert.equal((await backToForm(ana)).room, room.room);
});

test('a closed room: the page says so instead of reconnecting', async () => {
  const response = await fetch(`${server.url}/api/rooms/${room.room}`, {
    method: 'DELETE', headers: { authorization: `Bearer ${ADMIN}` },
  });
  assert.equal(response.status, 204);
  await until(bo, () => document.querySelector('#ending:not([hidden])')?.dataset.ending === 'room_closed');
  assert.equal(await bo.evaluate(() => window.__softroom.state), 'closed');
  assert.match(await bo.textContent('#ending'), /The room was closed/);
  await screenshot(bo, 'trainee-room-closed');
});
