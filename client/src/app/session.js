// A session in a room: the connection, the tissue it delivers and the room state, glued
// together. Network delivers state (frames into TissueState, messages into RoomState); the
// page's views read them. Also keeps the figures the HUD and the tests read (apply time, rates).
import { Connection, socketUrl } from '../net/connection.js';
import { RoomState } from '../state/room-state.js';
import { TissueState } from '../state/tissue-state.js';

const SAMPLES = 512;

/** A rolling window of numbers with mean and percentiles. */
export class Samples {
  constructor(size = SAMPLES) {
    this.values = new Float64Array(size);
    this.count = 0;
    this.total = 0;
  }

  push(value) {
    this.values[this.count % this.values.length] = value;
    this.count++;
    this.total++;
  }

  list() {
    return Array.from(this.values.subarray(0, Math.min(this.count, this.values.length)));
  }

  summary() {
    const list = this.list().sort((a, b) => a - b);
    if (!list.length) return { n: 0, mean: null, p50: null, p95: null, max: null };
    const at = (q) => list[Math.min(list.length - 1, Math.floor(q * list.length))];
    const mean = list.reduce((a, b) => a + b, 0) / list.length;
    return { n: this.total, mean, p50: at(0.5), p95: at(0.95), max: list[list.length - 1] };
  }
}

export class Session {
  /** @param {{room, role, credentials, name, url?}} join */
  constructor(join) {
    this.join = join;
    this.room = new RoomState();
    this.tissue = null;
    this.applyMs = new Samples(); // per delta with nodes: positions written + normals recomputed
    this.deltaTotalMs = new Samples(); // the same deltas, decoding (SPEC §8.5 checks) included
    this.lastApplyMs = null;
    this.framesApplied = 0;
    this.deltaNodes = 0;
    this.largestDelta = null; // the largest delta applied (benchmarks replay it)
    this.listeners = [];
    this.connection = new Connection({ url: join.url ?? socketUrl(), ...join });
    this.connection.on('welcome', (frame) => this._welcome(frame));
    this.connection.on('frame', (frame) => this._frame(frame));
    this.connection.on('message', (message) => {
      this.room.handle(message);
      this._emit('message', message);
    });
    this.connection.on('state', (state) => this._emit('state', state));
    this.connection.on('close', (info) => this._emit('close', info));
  }

  on(fn) {
    this.listeners.push(fn);
  }

  _emit(type, value) {
    for (const fn of this.listeners) fn(type, value);
  }

  open() {
    this.connection.open();
    return this;
  }

  send(command) {
    return this.connection.send(command);
  }

  _welcome(frame) {
    this.room.welcome(frame.welcome, this.join.name);
    this.tissue = new TissueState(frame);
    this._emit('welcome', this.tissue);
    // A trainee's token does not read the room over REST; the grabs in force follow the
    // welcome as grab_granted messages anyway (rooms/members.py).
    if (this.join.role !== 'trainee') this._seedGrabs(frame.welcome.room);
  }

  async _seedGrabs(room) {
    try {
      const headers = { Authorization: `Bearer ${this.join.credentials}` };
      const response = await fetch(`/api/rooms/${encodeURIComponent(room)}`, { headers });
      if (response.ok) this.room.seedGrabs((await response.json()).users ?? []);
    } catch {
      // no REST (another server): the grabs show from their next event on
    }
  }

  _frame(frame) {
    if (!this.tissue) return;
    const start = performance.now();
    const result = this.tissue.apply(frame);
    const took = performance.now() - start;
    if (result === null) {
      this.connection.ack(this.tissue.frameSeq, { urgent: true });
      return;
    }
    this.framesApplied++;
    if (frame.kind === 'delta' && result.nodes > 0) {
      this.applyMs.push(took);
      this.deltaTotalMs.push(took + (frame.decodeMs ?? 0));
      this.lastApplyMs = took;
      this.deltaNodes = result.nodes;
      if (result.nodes >= (this.largestDelta?.nodeIndex.length ?? 0)) this.largestDelta = frame;
    }
    this.connection.ack(frame.frameSeq);
    this._emit('frame', frame);
  }
}
