// Issue 19 in the browser: the instructor sets the room's force limits from the dashboard (the
// trainee's gauge takes them), the trainee pulls past them (her page warns, the dashboard's log
// has the breaches, her force–time chart has the limit lines); the room is closed, and the
// operator opens the finished session from the room's Sessions list as a replay, scrubs its
// timeline, plays it, follows the trainee, sees her force chart with the limits and the hash
// status, and downloads the report. Screenshots: test-artifacts/e2e/replay-*.png.
import assert from 'node:assert/strict';
import { readFile } from 'node:fs/promises';
import { after, before, test } from 'node:test';
import { ADMIN, createRoom, dragNode, invite, launchBrowser, screenshot, startServer, topNode, until } from './harness.mjs';

const WARNING_N = 0.2;
const DAMAGE_N = 0.4;
let server;
let browser;
let room;
let ana;
let teacher;
const pageErrors = [];

const live = (page) =>
  until(page, () => {
    const f = window.__softroom?.figures?.();
    return f && f.state === 'live' && f.framesApplied >= 1 && f.renders >= 1;
  }, undefined, 30_000);

before(async () => {
  server = await startServer();
  browser = await launchBrowser();
  room = await createRoom(server, { phantom: 'paper-box' });
  ana = await browser.page({ width: 800, height: 600 });
  teacher = await browser.page({ width: 1280, height: 800 });
  for (const page of [ana, teacher]) page.on('pageerror', (e) => pageErrors.push(e.message));
  await ana.goto((await invite(server, room.room, 'trainee', 'Ana')).link);
  await teacher.goto((await invite(server, room.room, 'instructor', 'Teacher')).link);
  await live(ana);
  await until(teacher, () => window.__softroom?.dashboard?.session?.room.settings?.force_limits, undefined, 30_000);
});

after(async () => {
  await browser?.close();
  await server?.stop();
});

test("the instructor's limits reach the trainee's gauge", async () => {
  const form = '[data-form=assessment]';
  await teacher.fill(`${form} input[name=warning]`, '3');
  await teacher.fill(`${form} input[name=damage]`, '1');
  await teacher.click(`${form} button[type=submit]`);
  assert.match(await teacher.textContent('#assessment [data-k=error]'), /at most the damage limit/);
  await teacher.fill(`${form} input[name=warning]`, String(WARNING_N));
  await teacher.fill(`${form} input[name=damage]`, String(DAMAGE_N));
  await teacher.fill(`${form} input[name=task]`, 'retraction');
  await teacher.click(`${form} button[type=submit]`);
  await until(ana, (w) => document.querySelector('.gauge-mark.warning')?.title === `warning ${w} N`, WARNING_N);
  assert.equal(await ana.getAttribute('.gauge-mark.damage', 'title'), `damage ${DAMAGE_N} N`);
  assert.match(await ana.textContent('#hud [data-k=notice]'), /changed the force limits/);
  assert.equal(await ana.textContent('#hud [data-k=task]'), 'task: retraction');
  await until(teacher, (d) => /damage 0\.4 N/.test(document.querySelector('#assessment [data-k=now]').textContent), DAMAGE_N);
});

test('a pull past the limits: the trainee is warned, the dashboard logs the breach and charts the limits', async () => {
  const node = await topNode(ana);
  await dragNode(ana, node, 30, -90, { steps: 30, release: false });
  await until(ana, () => document.querySelector('.gauge').dataset.level === 'over', undefined, 20_000);
  assert.match(await ana.textContent('.gauge'), /over the limit of 0\.4 N/);
  await until(ana, () => /too hard: past the damage limit of 0\.4 N \(\d+\.\d\d N\)/.test(document.querySelector('#hud [data-k=notice]').textContent));
  await screenshot(ana, 'replay-trainee-over');
  await until(teacher, () => [...document.querySelectorAll('#log [data-kind=force_breach]')].some((e) => /Ana over the damage limit/.test(e.textContent)));
  const chart = await until(teacher, () => {
    const box = document.querySelector('.force-chart');
    const data = Object.values(window.__softroom.dashboard.forceCharts.data())[0];
    const at = data ? data[1].indexOf(Math.max(...data[1])) : -1;
    return box && data?.[0].length > 3 && { warning: box.dataset.warningN, damage: box.dataset.damageN, levels: [data[2][at], data[3][at]], peak: data[1][at] };
  });
  assert.deepEqual([chart.warning, chart.damage, chart.levels], [String(WARNING_N), String(DAMAGE_N), [WARNING_N, DAMAGE_N]]);
  assert.ok(chart.peak > DAMAGE_N, `peak ${chart.peak} N`);
  await ana.waitForTimeout(1500); // a second and more of holding: a hash and grasp time recorded
  await ana.mouse.up();
  await until(ana, () => window.__softroom.users().find((u) => u.user === window.__softroom.self)?.grab === null);
  await screenshot(teacher, 'replay-live-dashboard');
});

let dash;

test("the finished session is in the room's list and opens as a replay", async () => {
  const closed = await fetch(`${server.url}/api/rooms/${room.room}/close`, { method: 'POST', headers: { Authorization: `Bearer ${ADMIN}` } });
  assert.equal(closed.ok, true, `close: ${closed.status}`);
  dash = await browser.page({ width: 1280, height: 900 });
  dash.on('pageerror', (e) => pageErrors.push(e.message));
  await dash.goto(`${server.url}/dashboard/#credentials=${ADMIN}`);
  const row = `#rooms li[data-room="${room.room}"]`;
  await dash.waitForSelector(`${row} [data-act=sessions]`, { timeout: 20_000 });
  await dash.click(`${row} [data-act=sessions]`);
  await dash.waitForSelector('#sessions-panel li[data-session]', { timeout: 20_000 });
  const session = await dash.getAttribute('#sessions-panel li[data-session]', 'data-session');
  assert.match(session, /^s-/);
  assert.equal(await dash.getAttribute('#sessions-panel li[data-session]', 'data-state'), 'complete');
  assert.match(await dash.textContent('#sessions-panel li[data-session]'), /Ana/);
  await dash.click('#sessions-panel li[data-session] [data-act=replay]');
  await until(dash, () => window.__softroom.dashboard.session?.room.replay !== null && window.__softroom.dashboard.replay.assessment, undefined, 30_000);
  assert.equal(await dash.isVisible('#replay'), true);
  assert.equal(await dash.isVisible('#commands'), false); // a replay is read-only
  assert.match(await dash.textContent('#room-title'), new RegExp(`Replay of ${session}`));
  // The timeline has Ana's grasp and her breaches.
  await dash.waitForSelector('#replay .timeline g rect.grasp');
  assert.ok((await dash.locator('#replay .timeline rect.breach[data-level=damage]').count()) >= 1);
});

test('scrubbing seeks the replay; play, speed and pause; follow Ana; her chart has the limits', async () => {
  const replay = () => dash.evaluate(() => window.__softroom.dashboard.session.room.replay);
  const first = await replay();
  const target = Math.round(first.start_tick + 0.5 * (first.end_tick - first.start_tick));
  await dash.locator('#replay [data-k=scrub]').fill('500');
  await until(dash, (t) => Math.abs(window.__softroom.dashboard.session.room.replay.tick - t) <= 1, target, 20_000);
  await until(dash, () => document.querySelector('#replay .timeline .cursor') !== null);
  await dash.selectOption('#replay [data-k=speed]', '8');
  await until(dash, () => window.__softroom.dashboard.session.room.replay.speed === 8);
  await dash.click('#replay [data-act=play]');
  await until(dash, (t) => window.__softroom.dashboard.session.room.replay.tick > t, target, 20_000);
  await dash.click('#replay [data-act=play]'); // now "Pause"
  await until(dash, () => window.__softroom.dashboard.session.room.replay.playing === false);
  const hash = await dash.getAttribute('#replay [data-k=hash]', 'data-status');
  assert.ok(['ok', 'unchecked'].includes(hash), `hash status ${hash}: ${await dash.textContent('#replay [data-k=hash]')}`);
  const ana = await dash.evaluate(() => window.__softroom.dashboard.replay.trainees(window.__softroom.dashboard.session.room).find((t) => t.name === 'Ana'));
  await dash.selectOption('#replay [data-k=follow]', String(ana.user));
  const chart = await until(dash, (user) => {
    const boxes = [...document.querySelectorAll('.force-chart')];
    const data = window.__softroom.dashboard.forceCharts.data()[user];
    const at = data ? data[1].indexOf(Math.max(...data[1])) : -1; // the limits in force at the peak
    return boxes.length === 1 && boxes[0].dataset.followed === 'true' && data?.[0].length > 3 && {
      levels: [data[2][at], data[3][at]], peak: data[1][at],
    };
  }, ana.user);
  assert.deepEqual(chart.levels, [WARNING_N, DAMAGE_N]);
  assert.ok(chart.peak > DAMAGE_N, `peak ${chart.peak} N in the replayed chart`);
  // The session's assessment: Ana's peak past the damage limit, her retraction attempts counted.
  const summary = await dash.evaluate(() => [...document.querySelectorAll('#replay .replay-summary tbody tr')]
    .map((tr) => [...tr.cells].map((td) => td.textContent)));
  assert.equal(summary.length, 1);
  assert.equal(summary[0][0], 'Ana');
  assert.ok(Number(summary[0][1]) > DAMAGE_N, `peak ${summary[0][1]} N`);
  assert.match(summary[0][8], /^\d+ of [1-9]\d* passed#1 retraction (passed|failed): target_displacement_mm /);
  assert.match(await dash.textContent('#replay .replay-summary .hint'), /task: /);
  assert.equal(await dash.locator('#users-table [data-act]').count(), 0); // nothing to release in a replay
  await dash.screenshot({ path: await screenshot(dash, 'replay-dashboard'), fullPage: true });
});

test('the report downloads from the replay', async () => {
  const [download] = await Promise.all([dash.waitForEvent('download'), dash.click('#replay [data-report=html]')]);
  assert.match(download.suggestedFilename(), /\.html$/);
  const html = await readFile(await download.path(), 'utf8');
  assert.match(html, /<html/i);
  assert.match(html, /Ana/);
  const [csv] = await Promise.all([dash.waitForEvent('download'), dash.click('#replay [data-report=csv]')]);
  assert.match(await readFile(await csv.path(), 'utf8'), /Ana/);
  assert.equal(await dash.textContent('#replay [data-k=error]'), '');
  assert.deepEqual(pageErrors, []);
});
