// JavaScript half of `softroom bench protocol` (bench/protocol.py runs it).
// Usage: node protocol/js/bench.mjs WORKLOAD.bin REPEATS > result.json
// WORKLOAD.bin: u32 length + a full-form snapshot frame, then u32 length + a full-form delta
// frame (this codec's own format, so the content is exactly what the Python side measured).
import { readFileSync } from 'node:fs';

import { boxAround, decodeBinary, encodeDelta, encodeSnapshot } from './wire/index.js';

const [workloadPath, repeatsText] = process.argv.slice(2);
const repeats = Number(repeatsText ?? 20);
const raw = readFileSync(workloadPath);
const bytes = new Uint8Array(raw.buffer, raw.byteOffset, raw.byteLength);
const view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
const snapLength = view.getUint32(0, true);
const snapshot = decodeBinary(bytes.slice(4, 4 + snapLength));
const deltaLength = view.getUint32(4 + snapLength, true);
const delta = decodeBinary(bytes.slice(8 + snapLength, 8 + snapLength + deltaLength));

function median(values) {
  const sorted = [...values].sort((a, b) => a - b);
  const mid = sorted.length >> 1;
  return sorted.length % 2 ? sorted[mid] : (sorted[mid - 1] + sorted[mid]) / 2;
}

function time(fn) {
  for (let i = 0; i < 3; i++) fn(); // warm-up: let the JIT compile
  const samples = [];
  for (let i = 0; i < repeats; i++) {
    const start = process.hrtime.bigint();
    fn();
    samples.push(Number(process.hrtime.bigint() - start) / 1e6);
  }
  return median(samples);
}

function measure(_frame, k, encode, decode) {
  const encoded = encode();
  return {
    bytes: encoded.length,
    bytes_per_moved_node: encoded.length / k,
    encode_ms: time(encode),
    decode_ms: time(() => decode(encoded)),
  };
}

function forms(frame) {
  const k = frame.nodeIndex.length;
  const position = Float32Array.from(frame.nodePosition);
  const box = boxAround(position, 0.01);
  const isSnapshot = frame.kind === 'snapshot';
  const encodeFrame = (options) => () =>
    isSnapshot
      ? encodeSnapshot(frame.frameSeq, frame.tick, frame.timeS, position, options)
      : encodeDelta(frame.frameSeq, frame.baseSeq, frame.tick, frame.timeS, frame.nodeIndex, position, {
          ...options,
          nodeTotal: frame.nodeTotal,
        });
  const encoder = new TextEncoder();
  const decoder = new TextDecoder();
  return {
    full: measure(frame, k, encodeFrame({}), decodeBinary),
    quantised: measure(frame, k, encodeFrame({ box }), decodeBinary),
    json: measure(
      frame,
      k,
      () => {
        // The frame's content as JSON; a snapshot, like the binary one, lists no indices.
        const obj = {
          kind: frame.kind,
          frame_seq: frame.frameSeq,
          base_seq: frame.baseSeq,
          tick: frame.tick,
          time_s: frame.timeS,
          node_total: frame.nodeTotal,
        };
        if (!isSnapshot) obj.node_index = Array.from(frame.nodeIndex);
        obj.node_position = Array.from(position);
        return encoder.encode(JSON.stringify(obj));
      },
      (data) => {
        const obj = JSON.parse(decoder.decode(data));
        return [Uint32Array.from(obj.node_index ?? []), Float32Array.from(obj.node_position)];
      },
    ),
  };
}

process.stdout.write(
  JSON.stringify({
    node: process.version,
    repeats,
    statistic: 'median',
    snapshot: forms(snapshot),
    delta: forms(delta),
  }),
);
