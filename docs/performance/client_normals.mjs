// The cost of the smooth normals as the surface deforms (client/src/state/surface.js): the local
// pass over the triangles around the moved nodes against three.js-style whole-surface
// recomputation, on the paper box's lattice surface, for a grab's moved set of about the size
// of the largest delta the browser tests see (1 172 nodes, docs/performance/client.md).
// Run: node docs/performance/client_normals.mjs  (medians and ranges over alternating batches)
import { computeNormals, nodeTriangles, updateNormals } from '../../client/src/state/surface.js';

function boxModel(nx, ny, nz, h = 0.004) {
  const id = (i, j, k) => (i * ny + j) * nz + k;
  const position = new Float32Array(3 * nx * ny * nz);
  for (let i = 0; i < nx; i++)
    for (let j = 0; j < ny; j++) for (let k = 0; k < nz; k++) position.set([i * h, j * h, k * h], 3 * id(i, j, k));
  const triangle = [];
  const quad = (a, b, c, d) => triangle.push(a, b, c, a, c, d);
  for (let i = 0; i < nx - 1; i++)
    for (let k = 0; k < nz - 1; k++) {
      quad(id(i, ny - 1, k), id(i, ny - 1, k + 1), id(i + 1, ny - 1, k + 1), id(i + 1, ny - 1, k));
      quad(id(i, 0, k), id(i + 1, 0, k), id(i + 1, 0, k + 1), id(i, 0, k + 1));
    }
  for (let j = 0; j < ny - 1; j++) {
    for (let k = 0; k < nz - 1; k++) {
      quad(id(0, j, k), id(0, j + 1, k), id(0, j + 1, k + 1), id(0, j, k + 1));
      quad(id(nx - 1, j, k), id(nx - 1, j, k + 1), id(nx - 1, j + 1, k + 1), id(nx - 1, j + 1, k));
    }
    for (let i = 0; i < nx - 1; i++) {
      quad(id(i, j, 0), id(i + 1, j, 0), id(i + 1, j + 1, 0), id(i, j + 1, 0));
      quad(id(i, j, nz - 1), id(i, j + 1, nz - 1), id(i + 1, j + 1, nz - 1), id(i + 1, j, nz - 1));
    }
  }
  return { position, triangle: Uint32Array.from(triangle), nodeTotal: nx * ny * nz };
}

/** The `count` nodes nearest the top face's centre (a grab's neighbourhood), increasing. */
function grabbed(position, count) {
  let top = -Infinity;
  let cx = 0;
  let cz = 0;
  for (let i = 0; i < position.length; i += 3) {
    top = Math.max(top, position[i + 1]);
    cx = Math.max(cx, position[i]);
    cz = Math.max(cz, position[i + 2]);
  }
  const nodes = Array.from({ length: position.length / 3 }, (_, n) => n);
  const d = (n) => Math.hypot(position[3 * n] - cx / 2, position[3 * n + 1] - top, position[3 * n + 2] - cz / 2);
  nodes.sort((a, b) => d(a) - d(b));
  return Uint32Array.from(nodes.slice(0, count).sort((a, b) => a - b));
}

const median = (xs) => xs.slice().sort((a, b) => a - b)[Math.floor(xs.length / 2)];

function measure(name, model, movedCount, batches = 15, repeat = 200) {
  const { position, triangle, nodeTotal } = model;
  const normal = new Float32Array(position.length);
  const adjacency = nodeTriangles(triangle, nodeTotal);
  const touched = new Uint8Array(nodeTotal);
  const scratch = new Uint32Array(nodeTotal);
  const moved = grabbed(position, movedCount);
  computeNormals(triangle, position, normal);
  let surfaceNormals = 0;
  const local = [];
  const whole = [];
  for (let b = -2; b < batches; b++) {
    // the first two batches warm the JIT up and are not kept
    let t = performance.now();
    for (let r = 0; r < repeat; r++)
      surfaceNormals = updateNormals(adjacency, triangle, position, normal, moved, touched, scratch);
    const localMs = (performance.now() - t) / repeat;
    t = performance.now();
    for (let r = 0; r < repeat / 10; r++) computeNormals(triangle, position, normal);
    const wholeMs = (performance.now() - t) / (repeat / 10);
    if (b < 0) continue;
    local.push(localMs);
    whole.push(wholeMs);
  }
  const ms = (xs) => `${median(xs).toFixed(4)} ms (${Math.min(...xs).toFixed(4)}–${Math.max(...xs).toFixed(4)})`;
  console.log(
    `${name}: ${nodeTotal} nodes, ${triangle.length / 3} triangles; ${moved.length} moved nodes → ` +
      `${surfaceNormals} normals: local ${ms(local)}, whole surface ${ms(whole)}, ` +
      `ratio ${(median(whole) / median(local)).toFixed(1)}×`,
  );
}

measure('paper box 30×15×30', boxModel(30, 15, 30), 1172);
measure('paper box 30×15×30', boxModel(30, 15, 30), 300);
measure('box 64×32×64', boxModel(64, 32, 64), 1172);
