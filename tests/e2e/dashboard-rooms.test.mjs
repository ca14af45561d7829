// The operator's dashboard manages a room from its left panel (issue 18, item 5): creates it,
// invites two trainees by name at once (the batch route) and sees their links once (and as a
// CSV download), revokes one (that trainee's page says the link was not accepted; the other
// joins, and Open watches the room), closes the room, reopens it and deletes it after a
// confirmation. A server error shows in the panel; an observer's invitation sees its one room
// with no management actions. With two workers, another worker's room says who serves it and
// how old its figures are (web.summaries). Screenshots: test-artifacts/e2e/dashboard-rooms.png,
// dashboard-rooms-workers.png.
import assert from 'node:assert/strict';
import { readFile } from 'node:fs/promises';
import { after, before, test } from 'node:test';
import { ADMIN, createRoom, launchBrowser, screenshot, startServer, until } from './harness.mjs';

const ROOM = 'ward-1';
const row = `#rooms li[data-room="${ROOM}"]`;
let server;
let browser;
let dash;
const pageErrors = [];

before(async () => {
  server = await startServer();
  browser = await launchBrowser();
  dash = await browser.page({ width: 1280, height: 800 });
  dash.on('pageerror', (e) => pageErrors.push(e.message));
  await dash.goto(`${server.url}/dashboard/#credentials=${ADMIN}`);
});

after(async () => {
  await browser?.close();
  await server?.stop();
});

const stateOf = (page) => page.evaluate((r) => document.querySelector(`${r} [data-k=state]`)?.textContent ?? null, row);

async function clickConfirm(page, selector, title) {
  await page.click(selector);
  await page.waitForSelector('dialog.confirm[open]');
  assert.match(await page.textContent('dialog.confirm[open] h2'), title);
  await page.click('dialog.confirm [data-confirm=yes]');
}

test('the operator creates a room from the panel; a second one with its id shows the server error', async () => {
  await until(dash, () => document.querySelector('[data-form=new-room] select[name=phantom]').options.length > 0);
  await dash.click('[data-k=new-room] summary');
  await dash.fill('[data-form=new-room] input[name=room]', ROOM);
  await dash.selectOption('[data-form=new-room] select[name=phantom]', 'paper-box');
  await dash.click('[data-form=new-room] button[type=submit]');
  await dash.waitForSelector(row);
  assert.equal(await stateOf(dash), 'open');
  assert.match(await dash.textContent(`${row} small`), /paper-box · 0 users/);
  await dash.fill('[data-form=new-room] input[name=room]', ROOM);
  await dash.click('[data-form=new-room] button[type=submit]');
  await until(dash, () => document.querySelector('[data-k=new-error]').textContent.length > 0);
  assert.match(await dash.textContent('[data-k=new-error]'), /ward-1/);
});

let links;

test('two trainees invited by name at once: their links shown once, copied, and as CSV', async () => {
  await dash.click(`${row} [data-act=invite]`);
  await dash.fill('[data-form=invite] textarea[name=names]', 'Ana\nBo');
  await dash.click('[data-form=invite] button[type=submit]');
  await until(dash, () => document.querySelectorAll('[data-k=link-list] li').length === 2);
  links = await dash.evaluate(() =>
    Object.fromEntries([...document.querySelectorAll('[data-k=link-list] li')].map((li) =>
      [li.querySelector('span').textContent.split(' (')[0], li.querySelector('input').value])));
  assert.deepEqual(Object.keys(links), ['Ana', 'Bo']);
  assert.match(links.Ana, new RegExp(`/#room=${ROOM}&credentials=[^&]+&name=Ana$`));
  await dash.context().grantPermissions(['clipboard-read', 'clipboard-write'], { origin: server.url });
  await dash.click('[data-k=link-list] li:first-child [data-act=copy]');
  await until(dash, () => document.querySelector('[data-k=link-list] li [data-act=copy]').textContent === 'Copied');
  assert.equal(await dash.evaluate(() => navigator.clipboard.readText()), links.Ana);
  const [download] = await Promise.all([dash.waitForEvent('download'), dash.click('[data-k=links] [data-act=csv]')]);
  assert.equal(download.suggestedFilename(), `${ROOM}-links.csv`);
  const csv = await readFile(await download.path(), 'utf8');
  assert.equal(csv, `name,role,link\r\nAna,trainee,${links.Ana}\r\nBo,trainee,${links.Bo}\r\n`);
  await until(dash, () => [...document.querySelectorAll('[data-k=invitations] li')]
    .filter((li) => li.dataset.status === 'active').length === 2);
});

test('Bo revoked: his link is refused on the trainee page, Ana joins with hers', async () => {
  const bosRow = '[data-k=invitations] li:has-text("Bo")';
  await clickConfirm(dash, `${bosRow} [data-revoke]`, /Revoke this invitation\?/);
  await until(dash, () => [...document.querySelectorAll('[data-k=invitations] li')]
    .some((li) => li.textContent.includes('Bo') && li.dataset.status === 'revoked'));
  const bo = await browser.page({ width: 640, height: 480 });
  await bo.goto(links.Bo);
  await until(bo, () => document.querySelector('#ending:not([hidden])')?.dataset.ending === 'bad_link', undefined, 20_000);
  assert.match(await bo.textContent('#ending'), /This link was not accepted.*revoked/s);
  const ana = await browser.page({ width: 640, height: 480 });
  await ana.goto(links.Ana);
  await until(ana, () => window.__softroom?.figures?.().state === 'live', undefined, 20_000);
  await until(dash, (r) => /1 user: Ana/.test(document.querySelector(`${r} small`)?.textContent ?? ''), row);
  // Open watches the room: the people table has Ana.
  await dash.click(`${row} [data-act=open]`);
  await until(dash, () => [...document.querySelectorAll('#users-table tr')].some((tr) => tr.cells[0].textContent === 'Ana'));
  assert.equal(await dash.textContent('#room-title'), `Room ${ROOM} (instructor)`);
  const spill = await dash.evaluate(() => {
    const panel = document.querySelector('[data-panel=rooms]');
    return panel.scrollWidth - panel.clientWidth;
  });
  assert.ok(spill <= 1, `the rooms panel spills by ${spill} px`);
  await screenshot(dash, 'dashboard-rooms');
  await bo.close();
  await ana.close();
});

test("an observer's invitation sees its one room, read-only", async () => {
  await dash.selectOption('[data-form=invite] select[name=role]', 'observer');
  await dash.fill('[data-form=invite] textarea[name=names]', 'Olga');
  await dash.click('[data-form=invite] button[type=submit]');
  await until(dash, () => document.querySelector('[data-k=link-list] li span')?.textContent === 'Olga (observer)');
  const link = await dash.inputValue('[data-k=link-list] li input');
  const olga = await browser.page({ width: 1280, height: 800 });
  await olga.goto(link);
  await olga.waitForSelector(row);
  assert.equal(await olga.locator('#rooms li').count(), 1);
  assert.equal(await olga.locator('#rooms [data-act]').count(), 0);
  assert.equal(await olga.isVisible('[data-k=new-room]'), false);
  await olga.close();
});

test('closed, reopened, then deleted after a confirmation', async () => {
  await dash.click(`${row} [data-act=close]`);
  await until(dash, (r) => document.querySelector(`${r} [data-k=state]`)?.textContent === 'closed', row);
  assert.equal(await dash.locator(`${row} [data-act=invite]`).count(), 0);
  await dash.click(`${row} [data-act=reopen]`);
  await until(dash, (r) => document.querySelector(`${r} [data-k=state]`)?.textContent === 'open', row);
  await dash.click(`${row} [data-act=delete]`);
  await dash.waitForSelector('dialog.confirm[open]');
  await dash.click('dialog.confirm [data-confirm=no]');
  assert.equal(await stateOf(dash), 'open');
  await clickConfirm(dash, `${row} [data-act=delete]`, /Delete room ward-1 for good\?/);
  await dash.waitForSelector(row, { state: 'detached' });
  const listed = await (await fetch(`${server.url}/api/rooms`, { headers: { Authorization: `Bearer ${ADMIN}` } })).json();
  assert.deepEqual(listed.map((r) => r.room), []);
  assert.equal(await dash.textContent('[data-k=error]'), '');
  assert.deepEqual(pageErrors, []);
});

test('New room on a mesh file: without a file the panel says so; with one the room lists its file', async () => {
  await dash.click('[data-form=new-room] [data-act=upload]');
  await until(dash, () => /choose a mesh file first/.test(document.querySelector('[data-k=new-error]').textContent));
  // A closed cube surface, 2 cm a side: a hollow organ of 8 nodes.
  const cube = ['v 0 0 0', 'v 2 0 0', 'v 2 2 0', 'v 0 2 0', 'v 0 0 2', 'v 2 0 2', 'v 2 2 2', 'v 0 2 2',
    'f 1 3 2', 'f 1 4 3', 'f 5 6 7', 'f 5 7 8', 'f 1 2 6', 'f 1 6 5', 'f 2 3 7', 'f 2 7 6',
    'f 3 4 8', 'f 3 8 7', 'f 4 1 5', 'f 4 5 8'].join('\n');
  await dash.setInputFiles('[data-form=new-room] input[name=mesh]', { name: 'cube.obj', mimeType: 'text/plain', buffer: Buffer.from(cube) });
  await dash.selectOption('[data-form=new-room] select[name=units]', 'cm');
  await dash.fill('[data-form=new-room] input[name=room]', 'ward-2');
  await dash.click('[data-form=new-room] [data-act=upload]');
  await dash.waitForSelector('#rooms li[data-room="ward-2"]');
  assert.match(await dash.textContent('#rooms li[data-room="ward-2"] small'), /^cube\.obj · 0 users/);
  assert.equal(await dash.textContent('[data-k=new-error]'), '');
  assert.deepEqual(pageErrors, []);
});

/** The room as GET /api/rooms lists it at `url` (one worker's port), or undefined. */
async function listedAt(url, room) {
  const answer = await fetch(`${url}/api/rooms`, { headers: { authorization: `Bearer ${ADMIN}` } });
  return (await answer.json()).find((r) => r.room === room);
}

test("with two workers, another worker's room lists who serves it and how old its figures are", async () => {
  const workers = await startServer({ SOFTROOM_WORKERS: '2' });
  try {
    const { room } = await createRoom(workers, { phantom: 'paper-box', room: 'far-1' });
    const ports = [workers.port, workers.port + 1]; // worker k listens on P + k (web.supervisor)
    let remote = null; // the port of the worker that answers for it from a summary
    for (let tries = 0; remote === null && tries < 150; tries += 1) {
      for (const port of ports) {
        const listed = await listedAt(`http://127.0.0.1:${port}`, room);
        if (listed?.worker && listed.figures_age_s > 0) remote = { port, worker: listed.worker };
      }
      if (remote === null) await new Promise((r) => setTimeout(r, 100));
    }
    assert.ok(remote, 'neither worker lists the room from the other one’s summary');
    const page = await browser.page({ width: 1280, height: 800 });
    await page.goto(`http://127.0.0.1:${remote.port}/dashboard/#credentials=${ADMIN}`);
    const served = `#rooms li[data-room="${room}"] [data-k=served]`;
    await page.waitForSelector(served);
    const text = await page.textContent(served);
    assert.ok(text.startsWith(`on ${remote.worker}, figures `), text);
    assert.match(text, /, figures \d+(\.\d)? s old$/);
    await screenshot(page, 'dashboard-rooms-workers');
    await page.close();
  } finally {
    await workers.stop();
  }
});
