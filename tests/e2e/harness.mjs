// End-to-end harness: a real `softroom serve` on 127.0.0.1 (a free port, no demo room) serving
// the built client, and headless Chromium (Debian's package) driven by playwright-core.
// Screenshots go to test-artifacts/e2e/ at the repository root (kept by CI).
import { spawn } from 'node:child_process';
import { existsSync, mkdirSync, mkdtempSync, rmSync } from 'node:fs';
import { createRequire } from 'node:module';
import { createServer } from 'node:net';
import { tmpdir } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';

export const ROOT = resolve(dirname(fileURLToPath(import.meta.url)), '../..');
export const ARTIFACTS = join(ROOT, 'test-artifacts', 'e2e');
const require = createRequire(join(ROOT, 'client', 'package.json'));
const { chromium } = require('playwright-core');

export const CHROMIUM = process.env.SOFTROOM_CHROMIUM
  ?? ['/usr/bin/chromium', '/usr/bin/chromium-browser', '/usr/bin/google-chrome'].find((p) => existsSync(p));

function freePort() {
  return new Promise((done, fail) => {
    const probe = createServer();
    probe.unref();
    probe.on('error', fail);
    probe.listen(0, '127.0.0.1', () => {
      const { port } = probe.address();
      probe.close(() => done(port));
    });
  });
}

async function waitForHttp(url, process_, timeoutMs) {
  const deadline = Date.now() + timeoutMs;
  while (Date.now() < deadline) {
    if (process_.exitCode !== null) throw new Error(`the server exited with ${process_.exitCode}`);
    try {
      const response = await fetch(url);
      if (response.ok) return;
    } catch {
      // not listening yet
    }
    await new Promise((r) => setTimeout(r, 100));
  }
  throw new Error(`no answer from ${url} in ${timeoutMs} ms`);
}

/** The operator's token of the servers started here (SOFTROOM_ADMIN_TOKEN). */
export const ADMIN = 'e2e-operator-token';
const AS_ADMIN = { Authorization: `Bearer ${ADMIN}` };

/** Start `softroom serve`; returns {url, port, log(), stop()}. `env`: extra SOFTROOM_* settings. */
export async function startServer(env = {}) {
  if (!existsSync(join(ROOT, 'client', 'dist', 'index.html'))) {
    throw new Error('client/dist is not built: run `npm run build` in client/ (make test does)');
  }
  const port = await freePort();
  const exe = join(ROOT, '.venv', 'bin', 'softroom');
  // Each server its own data directory: test files run in parallel, one server per directory.
  const data = mkdtempSync(join(tmpdir(), 'softroom-e2e-'));
  const child = spawn(exe, ['serve', '--host', '127.0.0.1', '--port', String(port), '--no-demo', '--data', data], {
    cwd: ROOT, env: { ...process.env, SOFTROOM_LOG_LEVEL: 'warning', SOFTROOM_ADMIN_TOKEN: ADMIN, SOFTROOM_WORKERS: '1', ...env },
    stdio: ['ignore', 'pipe', 'pipe'],
  });
  let output = '';
  child.stdout.on('data', (d) => { output += d; });
  child.stderr.on('data', (d) => { output += d; });
  const url = `http://127.0.0.1:${port}`;
  try {
    await waitForHttp(`${url}/api/health`, child, 60_000);
  } catch (error) {
    child.kill('SIGKILL');
    throw new Error(`${error.message}\n${output}`);
  }
  return {
    url, port, log: () => output,
    async stop() {
      if (child.exitCode !== null) {
        rmSync(data, { recursive: true, force: true });
        return;
      }
      const exited = new Promise((r) => child.once('exit', r));
      child.kill('SIGINT');
      const timer = setTimeout(() => child.kill('SIGKILL'), 8000);
      await exited;
      clearTimeout(timer);
      rmSync(data, { recursive: true, force: true });
    },
  };
}

async function post(server, path, body) {
  const response = await fetch(`${server.url}${path}`, {
    method: 'POST', headers: { 'content-type': 'application/json', ...AS_ADMIN }, body: JSON.stringify(body),
  });
  const data = await response.json();
  if (response.status !== 201) throw new Error(`POST ${path}: ${response.status} ${JSON.stringify(data)}`);
  return data;
}

/** POST /api/rooms as the operator: the created room's {room, owner, …}. */
export function createRoom(server, body) {
  return post(server, '/api/rooms', body);
}

/** A personal invitation of `name` as `role`: {id, token, link, …} (the link opens its page). */
export function invite(server, room, role, name) {
  return post(server, `/api/rooms/${room}/invitations`, { role, name });
}

export async function roomInfo(server, room) {
  return (await fetch(`${server.url}/api/rooms/${room}`, { headers: AS_ADMIN })).json();
}

/** Headless Chromium with WebGL on SwiftShader; each page() is a new context (its own person). */
export async function launchBrowser() {
  if (!CHROMIUM) throw new Error('Chromium not found: apt-get install -y chromium (.ci/run does)');
  const args = [
    '--no-sandbox', '--headless=new', '--disable-gpu', '--disable-quic', '--no-first-run',
    '--disable-background-networking', '--disable-component-update', '--disable-sync',
    '--use-gl=angle', '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
    '--disable-background-timer-throttling', '--disable-renderer-backgrounding',
    '--disable-backgrounding-occluded-windows',
  ];
  // playwright-core gives the browser a fresh temporary profile (--user-data-dir) and removes it.
  const browser = await chromium.launch({ executablePath: CHROMIUM, headless: true, args });
  return {
    browser,
    async page(viewport = { width: 1000, height: 700 }) {
      const context = await browser.newContext({ viewport });
      const page = await context.newPage();
      page.on('console', (m) => { if (m.type() === 'error') console.log(`[page] ${m.text()}`); });
      page.on('pageerror', (e) => console.log(`[page error] ${e.message}`));
      return page;
    },
    close: () => browser.close(),
  };
}

/** A surface node on the organ's top face near its middle (x, z), offset by (fx, fz) of its size. */
export async function topNode(page, fx = 0, fz = 0) {
  return page.evaluate(([fx_, fz_]) => {
    const t = window.__softroom.session.tissue;
    const p = t.restPosition;
    let lo = [Infinity, Infinity, Infinity];
    let hi = [-Infinity, -Infinity, -Infinity];
    for (let i = 0; i < p.length; i++) {
      lo[i % 3] = Math.min(lo[i % 3], p[i]);
      hi[i % 3] = Math.max(hi[i % 3], p[i]);
    }
    const cx = (lo[0] + hi[0]) / 2 + fx_ * (hi[0] - lo[0]);
    const cz = (lo[2] + hi[2]) / 2 + fz_ * (hi[2] - lo[2]);
    let best = -1;
    let score = Infinity;
    for (let i = 0; i < t.nodeTotal; i++) {
      if (!t.surfaceNode[i] || p[3 * i + 1] < hi[1] - 1e-6) continue;
      const d = Math.hypot(p[3 * i] - cx, p[3 * i + 2] - cz);
      if (d < score) { score = d; best = i; }
    }
    return best;
  }, [fx, fz]);
}

/** Save a screenshot under test-artifacts/e2e/ and print where. */
export async function screenshot(page, name) {
  mkdirSync(ARTIFACTS, { recursive: true });
  const path = join(ARTIFACTS, `${name}.png`);
  await page.screenshot({ path });
  console.log(`screenshot: ${path}`);
  return path;
}

/** Wait until fn (in the page) returns a truthy value; returns it. On a timeout the error says
 * what the page said (its notice and status) and a screenshot is kept, so a rare miss can be read. */
export async function until(page, fn, arg, timeout = 15_000) {
  try {
    const handle = await page.waitForFunction(fn, arg, { timeout, polling: 50 });
    return handle.jsonValue();
  } catch (error) {
    const said = await page
      .evaluate(() => ({
        notice: window.__softroom?.notice?.() ?? null,
        status: document.getElementById('hud')?.dataset.status ?? null,
      }))
      .catch(() => null);
    await screenshot(page, `timeout-${Date.now()}`).catch(() => null);
    error.message += ` (the page: ${JSON.stringify(said)})`;
    throw error;
  }
}

/** Press on node `node`'s screen point, move by (dx, dy) px in `steps`, optionally release. */
export async function dragNode(page, node, dx, dy, { steps = 20, release = true } = {}) {
  const at = await page.evaluate((i) => window.__softroom.screenOf(i), node);
  await page.mouse.move(at.x, at.y);
  await page.mouse.down();
  for (let s = 1; s <= steps; s++) {
    await page.mouse.move(at.x + (dx * s) / steps, at.y + (dy * s) / steps);
    await page.waitForTimeout(16); // pointer events at about a display's rate
  }
  if (release) await page.mouse.up();
  return at;
}
