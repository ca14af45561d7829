// The render cost of the looks in headless Chromium (WebGL on SwiftShader), in one run: a page
// per variant on the same room, taking turns to render 3 frames each at a fixed scale
// (window.__softroom.benchmarkRender), round after round, so a busy spell of the machine falls
// on every variant alike; the organ at rest, no tool (a grasper adds five small draw calls).
// Timed twice: the wall time per frame in the page, and the CPU time of Chromium's GPU process
// (where SwiftShader renders; /proc/PID/stat) per frame, which a loaded machine disturbs far
// less than the wall time. Medians and quartiles, and each variant's median ratio to the
// first's in the same round.
// Run (after `make client`): node docs/performance/client_looks.mjs [phantom] [rounds]
import { execFileSync } from 'node:child_process';
import { readFileSync } from 'node:fs';
import { loadavg } from 'node:os';
import { createRoom, invite, launchBrowser, startServer, until } from '../../tests/e2e/harness.mjs';

const phantom = process.argv[2] ?? 'paper-box';
const rounds = Number(process.argv[3] ?? 30);
const VARIANTS = (process.env.LOOKS ?? 'look=plain;look=tissue&shading=phong;look=tissue&shading=physical').split(';');
const FIXED = 'scale=0.5&adaptive=0';
const FRAMES = 4;
const TICK_MS = 10; // /proc's clock ticks (USER_HZ 100)

const childrenOf = (pid) => {
  try {
    return execFileSync('pgrep', ['-P', String(pid)], { encoding: 'utf8' }).trim().split('\n');
  } catch {
    return []; // pgrep exits 1 when there are none
  }
};

const descendantsOf = (pid) => childrenOf(pid).flatMap((child) => [child, ...descendantsOf(child)]);

/** Our browser's GPU process (SwiftShader renders there): a descendant of this script. */
function gpuProcess() {
  const gpu = descendantsOf(process.pid).find((pid) => readFileSync(`/proc/${pid}/cmdline`, 'utf8').includes('--type=gpu-process'));
  if (!gpu) throw new Error('no GPU process found under the browser');
  return gpu;
}

/** CPU time of a process so far, ms (user + system). */
function cpuMs(pid) {
  const fields = readFileSync(`/proc/${pid}/stat`, 'utf8').split(') ')[1].split(' ');
  return (Number(fields[11]) + Number(fields[12])) * TICK_MS;
}

const server = await startServer();
const browser = await launchBrowser();
try {
  const room = await createRoom(server, { phantom });
  const open = async (name, query) => {
    const page = await browser.page({ width: 1000, height: 700 });
    page.setDefaultTimeout(120_000); // a loaded machine opens pages slowly
    const { link } = await invite(server, room.room, 'trainee', name);
    await page.goto(link.replace('/#', `/?${query}#`));
    await until(page, () => window.__softroom?.figures().state === 'live' && window.__softroom.figures().renders > 0, undefined, 120_000);
    return page;
  };
  const pages = [];
  for (const [i, variant] of VARIANTS.entries()) pages.push(await open(`V${i}`, `${FIXED}&${variant}`));
  const gpu = gpuProcess();
  const times = VARIANTS.map(() => []);
  const cpu = VARIANTS.map(() => []);
  const info = [];
  for (let r = 0; r < rounds; r++) {
    for (const [i, page] of pages.entries()) {
      const before = cpuMs(gpu);
      const result = await page.evaluate((n) => window.__softroom.benchmarkRender(n), FRAMES);
      cpu[i].push((cpuMs(gpu) - before) / (FRAMES + 1)); // benchmarkRender renders one more first
      times[i].push(result.msPerFrame);
      info[i] = result;
    }
  }
  const quantile = (xs, q) => xs.slice().sort((a, b) => a - b)[Math.floor(q * (xs.length - 1))];
  const median = (xs) => quantile(xs, 0.5);
  const summary = (series, i) => {
    const t = series[i];
    const ratio = median(t.map((x, r) => x / series[0][r]));
    return `${median(t).toFixed(1)} ms/frame (quartiles ${quantile(t, 0.25).toFixed(1)}–${quantile(t, 0.75).toFixed(1)}), ratio ${ratio.toFixed(2)}`;
  };
  // The CPU ratio of the sums: a round's ticks are too coarse for a ratio each.
  const total = (xs) => xs.reduce((a, b) => a + b, 0);
  for (const [i, variant] of VARIANTS.entries()) {
    console.log(
      `${phantom} ${variant}: ${info[i].drawCalls} draw calls, ${info[i].pixels} pixels; wall ${summary(times, i)}; ` +
        `GPU process CPU ${(total(cpu[i]) / cpu[i].length).toFixed(1)} ms/frame, ratio ${(total(cpu[i]) / total(cpu[0])).toFixed(2)}`,
    );
  }
  console.log(`load average at the end: ${loadavg().map((x) => x.toFixed(2)).join(' ')}`);
} finally {
  await browser.close();
  await server.stop();
}
