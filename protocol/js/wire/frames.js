// Binary frames: welcome, snapshot and delta (SPEC §8). Little-endian; every array is aligned
// to its element size from the start of the frame, so decoding makes typed-array views of the
// bytes (no copy, no loop) that go straight into a three.js BufferAttribute.
import { FRAME, FRAME_FLAGS, FRAME_KINDS, LIMITS, SUPPORTED_VERSIONS } from './codes.js';
import { checkMessage, parseJson } from './control.js';
import { ProtocolError } from './errors.js';

if (new Uint8Array(new Uint16Array([1]).buffer)[0] !== 1) {
  throw new Error('the softroom wire codec needs a little-endian host (SPEC §8.1)');
}

const MAGIC = FRAME.magic;
const VERSION = SUPPORTED_VERSIONS[SUPPORTED_VERSIONS.length - 1];
const QUANTISED = FRAME_FLAGS.quantised;
const INDEX_U16 = FRAME_FLAGS.index_u16;
const DISPLACEMENT = FRAME_FLAGS.displacement;
const ALL_FLAGS = QUANTISED | INDEX_U16 | DISPLACEMENT;
const COMMON = FRAME.common_header_bytes; // SPEC §8.1: magic, version, kind, flags, reserved
const STATE = FRAME.state_header_bytes; // SPEC §8.3
const BOX = FRAME.box_bytes; // SPEC §8.4
const WELCOME = FRAME.welcome_header_bytes; // SPEC §8.2
const MAX_BINARY = LIMITS.max_binary_bytes;
const MAX_NODES = LIMITS.max_nodes;
const MAX_TRIANGLES = LIMITS.max_triangles;
const MAX_U16_NODES = LIMITS.max_index_u16_nodes;
const QMAX = 65535;
const FLOAT32_MAX = 3.4028234663852886e38;
const encoder = new TextEncoder();

const pad = (length) => (4 - (length % 4)) % 4; // SPEC §8.1: zero bytes to a multiple of 4

/** The smallest float32 box holding `points` (flat xyz, m), grown by `marginM` (SPEC §8.4). */
export function boxAround(points, marginM = 0) {
  const low = [Infinity, Infinity, Infinity];
  const high = [-Infinity, -Infinity, -Infinity];
  for (let i = 0; i < points.length; i++) {
    const a = i % 3;
    if (points[i] < low[a]) low[a] = points[i];
    if (points[i] > high[a]) high[a] = points[i];
  }
  const minimum = [0, 1, 2].map((a) => nextDown(low[a] - marginM));
  const step = [0, 1, 2].map((a) => nextUp(Math.max((high[a] + marginM - minimum[a]) / QMAX, 1e-12)));
  return { minimum, step };
}

function nextDown(x) {
  const f = Math.fround(x);
  if (f <= x) return f;
  const bits = new Float32Array([f]);
  const u = new Int32Array(bits.buffer);
  u[0] += f > 0 ? -1 : 1;
  return bits[0];
}

function nextUp(x) {
  return -nextDown(-x);
}

/** A snapshot: every node's position, flat xyz (3N) m (SPEC §8.3). */
export function encodeSnapshot(frameSeq, tick, timeS, nodePosition, { box = null, displacement = false } = {}) {
  const position = positions(nodePosition);
  return encodeState(
    FRAME_KINDS.snapshot,
    frameSeq,
    0,
    tick,
    timeS,
    position.length / 3,
    null,
    position,
    box,
    displacement,
  );
}

/** A delta: the k nodes `nodeIndex` (increasing, < nodeTotal) at `nodePosition` (3k) m. */
export function encodeDelta(
  frameSeq,
  baseSeq,
  tick,
  timeS,
  nodeIndex,
  nodePosition,
  { nodeTotal, box = null, displacement = false },
) {
  const position = positions(nodePosition);
  if (nodeIndex.length * 3 !== position.length) {
    throw new ProtocolError('bad_count', `${nodeIndex.length} indices but ${position.length / 3} positions`);
  }
  return encodeState(
    FRAME_KINDS.delta,
    frameSeq,
    baseSeq,
    tick,
    timeS,
    nodeTotal,
    nodeIndex,
    position,
    box,
    displacement,
  );
}

/** The welcome frame: message as JSON, rest geometry (3N) m, surface triangles (3T) (SPEC §8.2). */
export function encodeWelcome(welcome, restPosition, triangle) {
  const text = encoder.encode(JSON.stringify(checkMessage('welcome', welcome)));
  const rest = positions(restPosition);
  if (triangle.length % 3 !== 0) throw new ProtocolError('bad_count', 'expected 3T triangle corners');
  const nodeTotal = rest.length / 3;
  const triangleCount = triangle.length / 3;
  welcomeCounts(text.length, nodeTotal, triangleCount);
  for (let i = 0; i < triangle.length; i++) {
    if (!(Number.isInteger(triangle[i]) && triangle[i] >= 0 && triangle[i] < nodeTotal)) {
      throw new ProtocolError('index_out_of_range', `triangle corners must be < ${nodeTotal}`);
    }
  }
  checkFinite(rest, 'rest position');
  const restAt = WELCOME + text.length + pad(WELCOME + text.length);
  const triangleAt = restAt + rest.length * 4;
  const bytes = new Uint8Array(limitSize(triangleAt + triangle.length * 4));
  const view = new DataView(bytes.buffer);
  writeCommon(bytes, view, FRAME_KINDS.welcome, 0);
  view.setUint32(8, text.length, true);
  view.setUint32(12, nodeTotal, true);
  view.setUint32(16, triangleCount, true);
  bytes.set(text, WELCOME);
  new Float32Array(bytes.buffer, restAt, rest.length).set(rest);
  new Uint32Array(bytes.buffer, triangleAt, triangle.length).set(triangle);
  return bytes;
}

/**
 * The frame in a binary WebSocket message (SPEC §8.5). A state frame is
 * { kind, frameSeq, baseSeq, tick, timeS, nodeTotal, nodeIndex (Uint16Array|Uint32Array view),
 *   nodePosition (Float32Array, 3k, m), nodePositionQ (Uint16Array|null), box, displacement };
 * a welcome is { kind: 'welcome', welcome, restPosition (Float32Array 3N), triangle (Uint32Array 3T) }.
 */
export function decodeBinary(data) {
  let bytes;
  if (data instanceof ArrayBuffer) bytes = new Uint8Array(data);
  else if (ArrayBuffer.isView(data)) bytes = new Uint8Array(data.buffer, data.byteOffset, data.byteLength);
  else throw new ProtocolError('bad_length', `expected bytes, got ${typeof data}`);
  if (bytes.length > MAX_BINARY) {
    throw new ProtocolError('too_large', `expected at most ${MAX_BINARY} bytes, got ${bytes.length}`);
  }
  if (bytes.byteOffset % 4 !== 0) bytes = bytes.slice(); // typed-array views need alignment
  if (bytes.length < COMMON) {
    throw new ProtocolError('truncated', `expected at least ${COMMON} bytes, got ${bytes.length}`);
  }
  const view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  if (bytes[0] !== MAGIC.charCodeAt(0) || bytes[1] !== MAGIC.charCodeAt(1)) {
    throw new ProtocolError('bad_magic', `expected '${MAGIC}'`);
  }
  const version = bytes[2];
  if (!SUPPORTED_VERSIONS.includes(version)) {
    throw new ProtocolError('unsupported_version', `expected ${SUPPORTED_VERSIONS}, got ${version}`);
  }
  const kind = bytes[3];
  if (!Object.values(FRAME_KINDS).includes(kind)) throw new ProtocolError('bad_kind', `kind ${kind}`);
  const flags = view.getUint16(4, true);
  if (flags & ~ALL_FLAGS || view.getUint16(6, true)) {
    throw new ProtocolError('bad_header', `unknown flags ${flags} or reserved bits`);
  }
  if (kind === FRAME_KINDS.welcome) return decodeWelcome(bytes, view, flags);
  return decodeState(bytes, view, kind, flags);
}

/** Write a decoded state frame into a client's flat positions (3N), e.g. a three.js attribute array. */
export function applyFrame(frame, nodePosition, restPosition = null) {
  const { nodeIndex, nodePosition: values, displacement } = frame;
  if (displacement && restPosition === null) throw new Error('a displacement frame needs restPosition');
  if (frame.kind === 'snapshot' && !displacement) {
    nodePosition.set(values);
    return;
  }
  for (let j = 0; j < nodeIndex.length; j++) {
    const i = nodeIndex[j] * 3;
    for (let a = 0; a < 3; a++) {
      nodePosition[i + a] = values[j * 3 + a] + (displacement ? restPosition[i + a] : 0);
    }
  }
}

// Shared pieces.

function limitSize(length) {
  if (length > MAX_BINARY) throw new ProtocolError('too_large', `frame of ${length} bytes over ${MAX_BINARY}`);
  return length;
}

function positions(nodePosition) {
  if (nodePosition.length % 3 !== 0) throw new ProtocolError('bad_count', 'expected 3k coordinates');
  return nodePosition instanceof Float32Array ? nodePosition : Float32Array.from(nodePosition);
}

function checkFinite(values, what) {
  for (let i = 0; i < values.length; i++) {
    if (!Number.isFinite(values[i])) throw new ProtocolError('not_finite', `a ${what} is NaN or infinite`);
  }
}

function checkUint(name, value) {
  if (!(Number.isInteger(value) && value >= 0 && value <= 0xffffffff)) {
    throw new ProtocolError('bad_value', `expected ${name} in 0..4294967295, got ${value}`);
  }
  return value;
}

function checkSequence(kind, frameSeq, baseSeq) {
  // SPEC §8.3: frame_seq ≥ 1; a snapshot's base is 0; a delta's base is in 1..frame_seq−1.
  if (frameSeq === 0) throw new ProtocolError('bad_sequence', 'frame_seq must be at least 1');
  if (kind === FRAME_KINDS.snapshot && baseSeq !== 0) {
    throw new ProtocolError('bad_sequence', `a snapshot's base_seq must be 0, got ${baseSeq}`);
  }
  if (kind === FRAME_KINDS.delta && !(baseSeq >= 1 && baseSeq < frameSeq)) {
    throw new ProtocolError('bad_sequence', `expected base_seq in 1..${frameSeq - 1}, got ${baseSeq}`);
  }
}

function checkCounts(kind, nodeTotal, nodeCount) {
  if (nodeTotal > MAX_NODES || nodeCount > MAX_NODES)
    throw new ProtocolError('too_large', `more than ${MAX_NODES} nodes`);
  if (nodeTotal === 0) throw new ProtocolError('bad_count', 'node_total must be at least 1');
  if (kind === FRAME_KINDS.snapshot && nodeCount !== nodeTotal) {
    throw new ProtocolError('bad_count', `a snapshot carries all ${nodeTotal} nodes, not ${nodeCount}`);
  }
  if (nodeCount > nodeTotal) throw new ProtocolError('bad_count', `${nodeCount} nodes of ${nodeTotal}`);
}

function checkTime(timeS) {
  if (typeof timeS !== 'number') throw new ProtocolError('bad_value', 'expected time_s in seconds');
  if (!Number.isFinite(timeS)) throw new ProtocolError('not_finite', 'time_s is NaN or infinite');
  if (timeS < 0) throw new ProtocolError('bad_value', `time_s must be ≥ 0, got ${timeS}`);
}

function checkBox(minimum, step) {
  if (![...minimum, ...step].every(Number.isFinite)) {
    throw new ProtocolError('not_finite', 'the quantisation box is NaN or infinite');
  }
  if (!step.every((s) => s > 0)) throw new ProtocolError('bad_value', 'quantisation steps must be > 0');
  if ([0, 1, 2].some((a) => minimum[a] + QMAX * step[a] > FLOAT32_MAX)) {
    throw new ProtocolError('bad_value', 'the quantisation box reaches beyond float32');
  }
}

function checkIndices(index, nodeTotal) {
  let outOfRange = false;
  let unordered = false;
  for (let j = 0; j < index.length; j++) {
    const i = index[j];
    if (!(Number.isInteger(i) && i >= 0 && i < nodeTotal)) outOfRange = true;
    if (j > 0 && !(i > index[j - 1])) unordered = true;
  }
  if (outOfRange) throw new ProtocolError('index_out_of_range', `node indices must be < ${nodeTotal}`);
  if (unordered) throw new ProtocolError('bad_order', 'node indices must be strictly increasing');
}

function writeCommon(bytes, view, kind, flags) {
  bytes[0] = MAGIC.charCodeAt(0);
  bytes[1] = MAGIC.charCodeAt(1);
  bytes[2] = VERSION;
  bytes[3] = kind;
  view.setUint16(4, flags, true);
}

// State frames (SPEC §8.3).

function encodeState(kind, frameSeq, baseSeq, tick, timeS, nodeTotal, index, position, box, displacement) {
  checkUint('frame_seq', frameSeq);
  checkUint('base_seq', baseSeq);
  checkUint('tick', tick);
  checkUint('node_total', nodeTotal);
  const count = position.length / 3;
  checkCounts(kind, nodeTotal, count);
  checkSequence(kind, frameSeq, baseSeq);
  checkTime(timeS);
  let flags = displacement ? DISPLACEMENT : 0;
  if (index !== null && nodeTotal <= MAX_U16_NODES) flags |= INDEX_U16; // SPEC §8.3
  let minimum = null;
  let step = null;
  if (box) {
    minimum = box.minimum.map(Math.fround);
    step = box.step.map(Math.fround);
    checkBox(minimum, step);
    flags |= QUANTISED;
  }
  const header = STATE + (box ? BOX : 0); // STATE counts the common header too
  const indexBytes = index === null ? 0 : count * (flags & INDEX_U16 ? 2 : 4);
  const positionAt = header + indexBytes + pad(header + indexBytes);
  if (index !== null) checkIndices(index, nodeTotal);
  checkFinite(position, 'node position');
  const bytes = new Uint8Array(limitSize(positionAt + count * (box ? 6 : 12)));
  const view = new DataView(bytes.buffer);
  writeCommon(bytes, view, kind, flags);
  view.setUint32(8, frameSeq, true);
  view.setUint32(12, baseSeq, true);
  view.setFloat64(16, timeS, true);
  view.setUint32(24, tick, true);
  view.setUint32(28, nodeTotal, true);
  view.setUint32(32, count, true);
  if (box)
    for (let a = 0; a < 3; a++) {
      view.setFloat32(40 + 4 * a, minimum[a], true);
      view.setFloat32(52 + 4 * a, step[a], true);
    }
  if (index !== null) {
    const Array_ = flags & INDEX_U16 ? Uint16Array : Uint32Array;
    new Array_(bytes.buffer, header, count).set(index);
  }
  if (box) {
    new Uint16Array(bytes.buffer, positionAt, count * 3).set(quantise(position, minimum, step));
  } else {
    new Float32Array(bytes.buffer, positionAt, count * 3).set(position);
  }
  return bytes;
}

function quantise(position, minimum, step) {
  // SPEC §8.4: q = floor((x − minimum)/step + 0.5) in double; 0 ≤ q ≤ 65535.
  const q = new Uint16Array(position.length);
  for (let i = 0; i < position.length; i++) {
    const a = i % 3;
    const v = Math.floor((position[i] - minimum[a]) / step[a] + 0.5);
    if (!(v >= 0 && v <= QMAX)) throw new ProtocolError('bad_value', 'a position lies outside the quantisation box');
    q[i] = v;
  }
  return q;
}

function decodeState(bytes, view, kind, flags) {
  const quantised = Boolean(flags & QUANTISED);
  const header = STATE + (quantised ? BOX : 0);
  if (bytes.length < header) {
    throw new ProtocolError('truncated', `expected a ${header}-byte header, got ${bytes.length} bytes`);
  }
  const frameSeq = view.getUint32(8, true);
  const baseSeq = view.getUint32(12, true);
  const timeS = view.getFloat64(16, true);
  const tick = view.getUint32(24, true);
  const nodeTotal = view.getUint32(28, true);
  const nodeCount = view.getUint32(32, true);
  if (view.getUint32(36, true)) throw new ProtocolError('bad_header', 'reserved word must be 0');
  checkCounts(kind, nodeTotal, nodeCount);
  const u16 = Boolean(flags & INDEX_U16);
  if (u16 && (kind === FRAME_KINDS.snapshot || nodeTotal > MAX_U16_NODES)) {
    throw new ProtocolError('bad_header', 'u16 indices only in a delta with N ≤ 65536');
  }
  checkSequence(kind, frameSeq, baseSeq);
  checkTime(timeS);
  let box = null;
  if (quantised) {
    const minimum = [0, 1, 2].map((a) => view.getFloat32(40 + 4 * a, true));
    const step = [0, 1, 2].map((a) => view.getFloat32(52 + 4 * a, true));
    checkBox(minimum, step);
    box = { minimum, step };
  }
  const isSnapshot = kind === FRAME_KINDS.snapshot;
  const indexBytes = isSnapshot ? 0 : nodeCount * (u16 ? 2 : 4);
  const positionAt = header + indexBytes + pad(header + indexBytes);
  const expected = positionAt + nodeCount * (quantised ? 6 : 12);
  if (bytes.length !== expected) {
    throw new ProtocolError('bad_length', `counts give ${expected} bytes, frame has ${bytes.length}`);
  }
  for (let i = header + indexBytes; i < positionAt; i++) {
    if (bytes[i]) throw new ProtocolError('bad_header', 'padding bytes must be 0');
  }
  const base = bytes.byteOffset;
  let nodeIndex;
  if (isSnapshot) {
    nodeIndex = new Uint32Array(nodeCount);
    for (let i = 0; i < nodeCount; i++) nodeIndex[i] = i;
  } else {
    nodeIndex = new (u16 ? Uint16Array : Uint32Array)(bytes.buffer, base + header, nodeCount);
    checkIndices(nodeIndex, nodeTotal);
  }
  let nodePosition;
  let nodePositionQ = null;
  if (quantised) {
    nodePositionQ = new Uint16Array(bytes.buffer, base + positionAt, nodeCount * 3);
    nodePosition = new Float32Array(nodeCount * 3);
    const { minimum, step } = box;
    for (let i = 0; i < nodePositionQ.length; i++) {
      const a = i % 3;
      nodePosition[i] = minimum[a] + nodePositionQ[i] * step[a]; // double, then float32 (SPEC §8.4)
    }
  } else {
    nodePosition = new Float32Array(bytes.buffer, base + positionAt, nodeCount * 3);
    checkFinite(nodePosition, 'node position');
  }
  return {
    kind: isSnapshot ? 'snapshot' : 'delta',
    frameSeq,
    baseSeq,
    tick,
    timeS,
    nodeTotal,
    nodeIndex,
    nodePosition,
    nodePositionQ,
    box,
    displacement: Boolean(flags & DISPLACEMENT),
  };
}

// Welcome (SPEC §8.2).

function welcomeCounts(jsonBytes, nodeTotal, triangleCount) {
  if (jsonBytes > LIMITS.max_text_bytes) throw new ProtocolError('too_large', 'welcome JSON too long');
  if (nodeTotal > MAX_NODES || triangleCount > MAX_TRIANGLES) {
    throw new ProtocolError('too_large', `over ${MAX_NODES} nodes or ${MAX_TRIANGLES} triangles`);
  }
  if (nodeTotal === 0) throw new ProtocolError('bad_count', 'a welcome needs at least one node');
}

function decodeWelcome(bytes, view, flags) {
  if (flags) throw new ProtocolError('bad_header', `a welcome has no flags, got ${flags}`);
  if (bytes.length < WELCOME) {
    throw new ProtocolError('truncated', `expected a ${WELCOME}-byte header, got ${bytes.length} bytes`);
  }
  const jsonBytes = view.getUint32(8, true);
  const nodeTotal = view.getUint32(12, true);
  const triangleCount = view.getUint32(16, true);
  if (view.getUint32(20, true)) throw new ProtocolError('bad_header', 'reserved word must be 0');
  welcomeCounts(jsonBytes, nodeTotal, triangleCount);
  const restAt = WELCOME + jsonBytes + pad(WELCOME + jsonBytes);
  const triangleAt = restAt + nodeTotal * 12;
  const expected = triangleAt + triangleCount * 12;
  if (bytes.length !== expected) {
    throw new ProtocolError('bad_length', `counts give ${expected} bytes, frame has ${bytes.length}`);
  }
  for (let i = WELCOME + jsonBytes; i < restAt; i++) {
    if (bytes[i]) throw new ProtocolError('bad_header', 'padding bytes must be 0');
  }
  const obj = parseJson(bytes.subarray(WELCOME, WELCOME + jsonBytes));
  if (obj.type !== 'welcome') throw new ProtocolError('unknown_type', `expected a welcome, got ${obj.type}`);
  const welcome = checkMessage('welcome', obj);
  const base = bytes.byteOffset;
  const restPosition = new Float32Array(bytes.buffer, base + restAt, nodeTotal * 3);
  checkFinite(restPosition, 'rest position');
  const triangle = new Uint32Array(bytes.buffer, base + triangleAt, triangleCount * 3);
  for (let i = 0; i < triangle.length; i++) {
    if (triangle[i] >= nodeTotal)
      throw new ProtocolError('index_out_of_range', `triangle corners must be < ${nodeTotal}`);
  }
  return { kind: 'welcome', welcome, restPosition, triangle };
}
