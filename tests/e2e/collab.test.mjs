// Two trainees and an instructor in one room, each in their own browser context: they see
// each other's grabs and names, a grab on a held node is refused and says who holds it, and the
// dashboard shows both users, live figures and charts, and its commands act on the room.
import assert from 'node:assert/strict';
import { after, before, test } from 'node:test';
import { createRoom, invite, launchBrowser, roomInfo, screenshot, startServer, topNode, until } from './harness.mjs';

let server;
let browser;
let room;
let ana;
let bo;
let dash;
let node;

const joined = (page) => until(page, () => {
  const f = window.__softroom?.figures?.();
  return f && f.state === 'live' && f.framesApplied >= 1 && f.renders >= 1;
});

before(async () => {
  server = await startServer();
  browser = await launchBrowser();
  // A lock radius of 1 cm: the nodes around a contact are leased with it (SPEC §7.7).
  room = await createRoom(server, { phantom: 'paper-box', lock_radius_m: 0.01 });
  const link = async (name) => (await invite(server, room.room, 'trainee', name)).link;
  ana = await browser.page({ width: 900, height: 640 });
  bo = await browser.page({ width: 900, height: 640 });
  await ana.goto(await link('Ana'));
  await bo.goto(await link('Bo'));
  await joined(ana);
  await joined(bo);
});

after(async () => {
  await browser?.close();
  await server?.stop();
});

async function press(page, i) {
  const at = await page.evaluate((n) => window.__softroom.screenOf(n), i);
  await page.mouse.move(at.x, at.y);
  await page.mouse.down();
  return at;
}

/** Drag the pressed button up and right from ``at``, in 15 moves a frame apart. */
async function pull(page, at) {
  for (let s = 1; s <= 15; s++) {
    await page.mouse.move(at.x + s * 2, at.y - s * 5);
    await page.waitForTimeout(16);
  }
}

/** Until ``page`` shows node ``i`` more than 3 mm from ``rest``. */
const movedOff = (page, i, rest) => until(page, ([n, r]) => {
  const v = window.__softroom.vertex(n);
  return Math.hypot(v[0] - r[0], v[1] - r[1], v[2] - r[2]) > 0.003;
}, [i, rest]);

test('each sees the other’s grab, tool and name', async () => {
  node = await topNode(ana);
  await press(ana, node);
  await until(ana, (n) => window.__softroom.users().find((u) => u.user === window.__softroom.self)?.grab === n, node);
  const seen = await until(bo, () => {
    const other = window.__softroom.users().find((u) => u.name === 'Ana');
    const label = [...document.querySelectorAll('.tool-label')].find((e) => e.textContent === 'Ana');
    return other?.grab != null && label && { grab: other.grab, colour: label.style.color };
  });
  assert.equal(seen.grab, node);
  assert.ok(seen.colour, 'Ana’s tag is in her colour');
  // The users panel re-renders on the next frame after the state changed: wait for it.
  await until(bo, () => /Ana[\s\S]*holding the organ/.test(document.querySelector('#users').textContent));
  assert.match(await bo.textContent('#users'), /Ana[\s\S]*holding the organ/);
});

test('a grab on the held node is refused and says who holds it', async () => {
  await press(bo, node);
  const notice = await until(bo, () => /refused/.test(window.__softroom.notice()) && window.__softroom.notice());
  assert.match(notice, /held by Ana/);
  await bo.mouse.up();
  await screenshot(bo, 'collab-bo-refused');
});

test('Ana pulls and Bo sees the surface move; Bo grabs elsewhere and Ana sees it', async () => {
  const rest = await bo.evaluate((i) => window.__softroom.vertex(i), node);
  await pull(ana, await ana.evaluate((i) => window.__softroom.screenOf(i), node));
  await movedOff(bo, node, rest);
  const other = await topNode(bo, 0.3, 0.3);
  await press(bo, other);
  const boGrab = await until(ana, () => window.__softroom.users().find((u) => u.name === 'Bo')?.grab ?? false);
  assert.ok(boGrab !== null);
  await until(ana, () => [...document.querySelectorAll('.tool-label')].some((e) => e.textContent === 'Bo'));
  await until(bo, () => [...document.querySelectorAll('.tool-label')].some((e) => e.textContent === 'Bo (you)'));
  await screenshot(ana, 'collab-ana');
  await screenshot(bo, 'collab-bo');
});

test('the dashboard shows both users, live figures and charts', async () => {
  dash = await browser.page({ width: 1400, height: 1000 });
  await dash.goto((await invite(server, room.room, 'instructor', 'Teacher')).link);
  await until(dash, (id) => document.querySelector('#rooms')?.textContent.includes(id), room.room);
  const rows = await until(dash, () => {
    const cells = [...document.querySelectorAll('#users-table tr')].map((tr) => [...tr.cells].map((c) => c.textContent.trim()));
    const ana_ = cells.find((c) => c[0] === 'Ana');
    const bo_ = cells.find((c) => c[0] === 'Bo');
    return ana_ && bo_ && ana_[2] !== '–' && ana_[3] !== '–' && ana_[4] !== '–' && { ana: ana_, bo: bo_ };
  }, undefined, 20_000);
  assert.equal(rows.ana[1], 'trainee');
  assert.ok(Number(rows.ana[3]) > 0, 'Ana’s force is shown');
  const points = await until(dash, () => window.__softroom.charts.points >= 2 && window.__softroom.charts.points, undefined, 20_000);
  assert.ok(points >= 2);
  assert.match(await dash.textContent('#figures'), /active nodes/);
  assert.match(await dash.textContent('#rooms'), /Ana[\s\S]*Bo|Bo[\s\S]*Ana/);
  await until(dash, () => window.__softroom.viewport.renders > 0 && window.__softroom.figures().framesApplied > 0);
  await screenshot(dash, 'dashboard');
});

test('the instructor freezes, resumes, sets depth and material, releases a grab, removes a user, resets', async () => {
  await dash.click('button[data-cmd=freeze]');
  await until(ana, () => window.__softroom.session.room.settings.frozen === true);
  await dash.click('button[data-cmd=resume]');
  await until(ana, () => window.__softroom.session.room.settings.frozen === false);
  await dash.selectOption('[data-form=depth] select[name=policy]', 'adaptive');
  await dash.fill('[data-form=depth] input[name=depth]', '7');
  await dash.click('[data-form=depth] button[type=submit]');
  // A depth the room's measured ticks cannot afford is bounded, after a warning (SPEC §7.10).
  await until(dash, () => document.querySelector('dialog.confirm[open]')
    || window.__softroom.session.room.settings.depth_policy === 'adaptive');
  let depth = 7;
  if (await dash.isVisible('dialog.confirm[open]')) {
    depth = Number((await dash.textContent('dialog.confirm [data-confirm=yes]')).match(/\d+/)[0]);
    await dash.click('dialog.confirm [data-confirm=yes]');
  }
  await until(ana, (d) => {
    const s = window.__softroom.session.room.settings;
    return s.depth_policy === 'adaptive' && s.depth === d;
  }, depth);
  await dash.fill('[data-form=material] input[name=ky]', '1'); // the paper's transverse isotropy
  await dash.click('[data-form=material] button[type=submit]');
  await until(ana, () => window.__softroom.session.room.settings.material.stiffness_n_per_m.join() === '10,1,10');
  // A fresh grab for Ana (a grab with no drag for lease_timeout_s expires by itself).
  await ana.mouse.up();
  await until(ana, () => window.__softroom.users().every((u) => u.user !== window.__softroom.self || u.grab === null));
  await press(ana, node);
  await until(ana, () => window.__softroom.users().find((u) => u.user === window.__softroom.self)?.grab != null);
  const anaId = await ana.evaluate(() => window.__softroom.self);
  await dash.click(`button[data-act=release_user][data-user="${anaId}"]`);
  await until(ana, () => /overridden/.test(window.__softroom.notice()));
  const boId = await bo.evaluate(() => window.__softroom.self);
  await dash.click(`button[data-act=remove_user][data-user="${boId}"]`);
  await dash.click('dialog.confirm [data-confirm=yes]'); // remove asks first
  await until(bo, () => window.__softroom.state === 'closed');
  await until(bo, () => document.querySelector('#ending')?.dataset.ending === 'removed');
  const info = await roomInfo(server, room.room);
  assert.deepEqual(info.users.map((u) => u.name).sort(), ['Ana', 'Teacher']);
  await until(dash, () => /removed/.test(document.querySelector('#log').textContent));
  await dash.click('button[data-cmd=reset]');
  await dash.click('dialog.confirm [data-confirm=yes]'); // reset asks first
  await until(ana, () => window.__softroom.events().some((e) => /: reset/.test(e.text)));
  await until(ana, () => window.__softroom.figures().maxDisplacementM < 1e-4);
  await screenshot(dash, 'dashboard-after-commands');
});

test('an observer on the dashboard follows the pull, has no commands, and holds the organ exactly at rest', async () => {
  const obs = await browser.page({ width: 1200, height: 900 });
  await obs.goto((await invite(server, room.room, 'observer', 'Olga')).link);
  await until(obs, () => window.__softroom.viewport?.renders > 0 && window.__softroom.figures?.().framesApplied > 0, undefined, 20_000);
  assert.equal(await obs.isHidden('#commands'), true);
  // Named by the invitation, whatever the page calls itself (it would be 'observer-…').
  const names = (await roomInfo(server, room.room)).users.filter((u) => u.role === 'observer').map((u) => u.name);
  assert.deepEqual(names, ['Olga']);
  const rest = await obs.evaluate((i) => window.__softroom.vertex(i), node);
  await ana.mouse.up(); // the reset above ended Ana's grab under a pressed button
  const at = await press(ana, node);
  await until(ana, () => window.__softroom.users().find((u) => u.user === window.__softroom.self)?.grab != null);
  await pull(ana, at);
  // Observers are sent what they can see (50 µm, rooms/watch.py): a 3 mm pull shows.
  await movedOff(obs, node, rest);
  await ana.mouse.up();
  // Released, the organ settles; once it rests the observer holds exactly what the trainee does.
  const same = async () => {
    const [a, o] = await Promise.all([ana, obs].map((p) => p.evaluate(() => ({
      rest: window.__softroom.figures().maxDisplacementM, tick: window.__softroom.session.tissue.tick,
      positions: Array.from(window.__softroom.session.tissue.position),
    }))));
    return a.rest < 1e-4 && a.tick === o.tick && a.positions.every((x, k) => x === o.positions[k]);
  };
  const deadline = Date.now() + 30_000;
  while (!(await same())) {
    assert.ok(Date.now() < deadline, 'the observer holds the trainee’s state once the organ rests');
    await obs.waitForTimeout(100);
  }
  await screenshot(obs, 'dashboard-observer');
});
