// Performance, measured in the page and reported (not asserted as timings): the paper's
// 30 × 15 × 30 box with two users dragging; each page's frame rate (animation frames per
// second), renders per second, state frames per second, and the time to apply a delta
// (positions written + normals recomputed; and with decoding; the page's clock is coarsened to
// 0.1 ms, so the largest delta is also replayed as a timed batch). Written to
// test-artifacts/e2e/performance.json. SOFTROOM_PERF_QUERY adds a query to the pages' links
// (e.g. `look=plain`, to compare the looks), SOFTROOM_PERF_USERS the number of users (2).
import assert from 'node:assert/strict';
import { mkdirSync, writeFileSync } from 'node:fs';
import { cpus } from 'node:os';
import { join } from 'node:path';
import { after, before, test } from 'node:test';
import { ARTIFACTS, createRoom, invite, launchBrowser, screenshot, startServer, topNode, until } from './harness.mjs';

const SECONDS = Number(process.env.SOFTROOM_PERF_SECONDS ?? 6);
const QUERY = process.env.SOFTROOM_PERF_QUERY ?? '';
const NAMES = ['Ana', 'Bo', 'Cy', 'Di', 'Ed'].slice(0, Number(process.env.SOFTROOM_PERF_USERS ?? 2));
let server;
let browser;

before(async () => {
  server = await startServer();
  browser = await launchBrowser();
});

after(async () => {
  await browser?.close();
  await server?.stop();
});

async function circle(page, node, seconds, radius = 40) {
  const at = await page.evaluate((i) => window.__softroom.screenOf(i), node);
  await page.mouse.move(at.x, at.y);
  await page.mouse.down();
  const end = Date.now() + seconds * 1000;
  for (let k = 0; Date.now() < end; k++) {
    const a = k * 0.12;
    await page.mouse.move(at.x + radius * Math.sin(a), at.y - radius * (1 - Math.cos(a)));
    await page.waitForTimeout(16);
  }
}

const snapshot = (page) => page.evaluate(() => ({ t: performance.now(), ...window.__softroom.figures() }));

test('users dragging the 30×15×30 box: frame rate and delta apply time', async () => {
  const room = await createRoom(server, { phantom: 'paper-box' });
  const pages = [];
  for (const name of NAMES) {
    const page = await browser.page({ width: 1000, height: 700 });
    const { link } = await invite(server, room.room, 'trainee', name);
    await page.goto(QUERY ? link.replace('/#', `/?${QUERY}#`) : link);
    await until(page, () => window.__softroom?.figures().state === 'live' && window.__softroom.figures().renders > 0);
    pages.push(page);
  }
  const nodes = [];
  for (let i = 0; i < pages.length; i++) nodes.push(await topNode(pages[i], -0.25 + (0.5 * i) / Math.max(pages.length - 1, 1), 0));
  // Reset the page's apply figures so they cover the drags only.
  await Promise.all(pages.map((p) => p.evaluate(() => {
    const s = window.__softroom.session;
    s.applyMs.count = s.applyMs.total = 0;
    s.deltaTotalMs.count = s.deltaTotalMs.total = 0;
  })));
  const before_ = await Promise.all(pages.map(snapshot));
  await Promise.all(pages.map((p, i) => circle(p, nodes[i], SECONDS)));
  const after_ = await Promise.all(pages.map(snapshot));
  await screenshot(pages[0], 'performance-ana-dragging');
  const replay = await pages[0].evaluate(() => window.__softroom.benchmarkDelta(300));
  await Promise.all(pages.map((p) => p.mouse.up()));
  const report = {
    model: '30×15×30 box (paper-box phantom), 13 500 nodes, 6 612 surface triangles',
    users_dragging: pages.length, seconds: SECONDS, query: QUERY, chromium: 'headless, WebGL on SwiftShader (software)', host_cpus: cpus().length,
    largest_delta_replayed: replay,
    pages: pages.map((_, i) => {
      const a = before_[i];
      const b = after_[i];
      const s = (b.t - a.t) / 1000;
      return {
        user: NAMES[i],
        draw_calls: b.drawCalls,
        frames_per_s: (b.frames - a.frames) / s,
        renders_per_s: (b.renders - a.renders) / s,
        state_frames_per_s: (b.framesApplied - a.framesApplied) / s,
        main_thread_ms_per_s_in_frame_loop: (b.loopMs - a.loopMs) / s,
        governed_render_scale_at_end: b.governedScale, base_render_scale: b.baseScale,
        render_scale_changes: b.scaleChanges,
        delta_apply_ms: b.applyMs,
        delta_decode_and_apply_ms: b.deltaTotalMs,
        last_delta_nodes: b.deltaNodes,
        rtt_ms: b.rttMs,
      };
    }),
  };
  mkdirSync(ARTIFACTS, { recursive: true });
  const path = join(ARTIFACTS, 'performance.json');
  writeFileSync(path, `${JSON.stringify(report, null, 2)}\n`);
  for (const p of report.pages) {
    console.log(`${p.user}: ${p.frames_per_s.toFixed(1)} frames/s, ${p.renders_per_s.toFixed(1)} renders/s, ` +
      `${p.state_frames_per_s.toFixed(1)} state frames/s, render scale while moving ` +
      `${p.governed_render_scale_at_end.toFixed(2)} (base ${p.base_render_scale}, ${p.render_scale_changes} changes); delta apply mean ${p.delta_apply_ms.mean?.toFixed(3)} ms ` +
      `p95 ${p.delta_apply_ms.p95?.toFixed(3)} ms (with decode ${p.delta_decode_and_apply_ms.mean?.toFixed(3)} ms) ` +
      `over ${p.delta_apply_ms.n} deltas of up to ${p.last_delta_nodes} nodes`);
  }
  console.log(`largest delta (${replay.nodes} nodes) replayed ×300: decode ${replay.decodeMs.toFixed(3)} ms + ` +
    `apply ${replay.applyMs.toFixed(3)} ms = ${replay.totalMs.toFixed(3)} ms per delta`);
  console.log(`performance report: ${path}`);
  for (const p of report.pages) assert.ok(p.delta_apply_ms.n > 0, 'deltas were applied while dragging');
  // Released, the tissue settles and the view renders once more at its base scale: sharp at rest.
  for (const page of pages) {
    await until(page, () => {
      const f = window.__softroom.figures();
      return f.renderScale === f.baseScale;
    }, undefined, 30_000);
  }
});
