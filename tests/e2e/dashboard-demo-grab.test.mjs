// The instructor's demonstration grab (issue 20): on the dashboard, with "Grab to demonstrate"
// pressed, the instructor grabs and pulls the organ; the trainee sees it move and the tool
// named for the instructor, and a grab of the held part is refused naming the instructor; let
// go, the tool goes. Unpressed, a press on the organ only turns the camera. An observer's
// dashboard has no such button. Screenshots: test-artifacts/e2e/dashboard-demo-grab.png,
// trainee-sees-demo-grab.png.
import assert from 'node:assert/strict';
import { after, before, test } from 'node:test';
import { createRoom, invite, launchBrowser, roomInfo, screenshot, startServer, topNode, until } from './harness.mjs';

let server;
let browser;
let room;
let dash;
let ana;
let node;
const pageErrors = [];

const live = (page) =>
  until(page, () => {
    const f = window.__softroom?.figures?.();
    return f && f.state === 'live' && f.framesApplied >= 1 && f.renders >= 1;
  }, undefined, 30_000);

const grabOf = (page, name) => page.evaluate((n) => window.__softroom.users().find((u) => u.name === n)?.grab ?? null, name);

before(async () => {
  server = await startServer();
  browser = await launchBrowser();
  room = await createRoom(server, { phantom: 'paper-box', lock_radius_m: 0.01 });
  dash = await browser.page({ width: 1280, height: 800 });
  dash.on('pageerror', (e) => pageErrors.push(e.message));
  ana = await browser.page({ width: 900, height: 640 });
  await dash.goto((await invite(server, room.room, 'instructor', 'Dr Grey')).link);
  await ana.goto((await invite(server, room.room, 'trainee', 'Ana')).link);
  await live(dash);
  await live(ana);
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

test('unpressed, a press on the organ turns the camera and grabs nothing', async () => {
  assert.equal(await dash.isVisible('#demo-grab'), true);
  assert.equal(await dash.getAttribute('#demo-grab', 'aria-pressed'), 'false');
  node = await topNode(dash);
  const at = await press(dash, node);
  await dash.mouse.move(at.x + 30, at.y, { steps: 5 });
  await dash.mouse.up();
  await dash.waitForTimeout(300);
  assert.equal(await grabOf(dash, 'Dr Grey'), null);
  assert.equal((await roomInfo(server, room.room)).users.find((u) => u.name === 'Dr Grey').grab_node, null);
});

test('pressed, the instructor pulls the organ; the trainee sees it move, named for the instructor', async () => {
  await dash.click('#demo-grab');
  assert.equal(await dash.getAttribute('#demo-grab', 'aria-pressed'), 'true');
  node = await topNode(dash); // the camera turned: the node's screen point moved with it
  const rest = await ana.evaluate((i) => window.__softroom.vertex(i), node);
  const at = await press(dash, node);
  const held = await until(dash, () => {
    const room_ = window.__softroom.session.room;
    return room_.users.get(room_.self)?.grab ?? false;
  });
  for (let s = 1; s <= 15; s++) {
    await dash.mouse.move(at.x + s, at.y - s * 5);
    await dash.waitForTimeout(16);
  }
  const label = await until(ana, () => [...document.querySelectorAll('.tool-label')].find((e) => e.textContent === 'Dr Grey')?.textContent);
  assert.equal(label, 'Dr Grey');
  await until(ana, ([n, r]) => {
    const v = window.__softroom.vertex(n);
    return Math.hypot(v[0] - r[0], v[1] - r[1], v[2] - r[2]) > 0.003;
  }, [held, rest]);
  await until(dash, () => [...document.querySelectorAll('.tool-label')].some((e) => e.textContent === 'Dr Grey (you)'));
  await screenshot(dash, 'dashboard-demo-grab');
  node = held;
});

test("a trainee's grab of the demonstrated part is refused naming the instructor", async () => {
  // A node 6 mm from the held one (the lease covers 1 cm): on the pulled slope, not its tip.
  const near = await topNode(ana, 0.05, 0);
  await press(ana, near);
  const notice = await until(ana, () => /refused/.test(window.__softroom.notice()) && window.__softroom.notice());
  assert.match(notice, /Dr Grey/);
  await ana.mouse.up();
  await screenshot(ana, 'trainee-sees-demo-grab');
});

test('let go, the tool goes; unpressing the button lets go of a grab too', async () => {
  await dash.mouse.up();
  await until(ana, () => ![...document.querySelectorAll('.tool-label')].some((e) => e.textContent === 'Dr Grey'));
  node = await topNode(dash, 0.25, 0.25); // on the flat top, away from the settling pull
  await press(dash, node);
  await until(ana, () => [...document.querySelectorAll('.tool-label')].some((e) => e.textContent === 'Dr Grey'));
  await dash.focus('#demo-grab'); // the canvas holds the pointer: the keyboard unpresses
  await dash.keyboard.press('Enter');
  await dash.mouse.up();
  assert.equal(await dash.getAttribute('#demo-grab', 'aria-pressed'), 'false');
  await until(ana, () => ![...document.querySelectorAll('.tool-label')].some((e) => e.textContent === 'Dr Grey'));
  assert.equal((await roomInfo(server, room.room)).users.find((u) => u.name === 'Dr Grey').grab_node, null);
  assert.deepEqual(pageErrors, []);
});

test("an observer's dashboard offers no grab", async () => {
  const obs = await browser.page({ width: 1280, height: 800 });
  await obs.goto((await invite(server, room.room, 'observer', 'Olu')).link);
  await live(obs);
  assert.equal(await obs.isHidden('#demo-grab'), true);
  await obs.close();
});
