// The connection to a room: one WebSocket (SPEC §1), the join, pings, acks, and reconnecting
// by itself. It delivers decoded messages and frames to listeners and sends commands; it knows
// nothing of the scene or the page.
//
// Moved (SPEC §1.7): a server that does not serve the room answers the join with `moved` and
// the URL of the one that does; the connection goes there at once (at most MAX_MOVES times in
// a row), and after a drop starts again from its own URL.
//
// Resume (SPEC §6.1): the welcome carries a secret `resume_token`; a reconnect sends it in its
// join, and the server gives the new connection the same identity (user id) while it keeps the
// dropped user (`resume_grace_s`). The token lives only in this object: a new page is a new user.
import {
  CLOSE_CODES,
  PROTOCOL_VERSION,
  decodeBinary,
  decodeControl,
  encodeControl,
} from '../../../protocol/js/wire/index.js';

/** Close codes after which reconnecting cannot help (SPEC §9.2). */
const FINAL = new Set([
  CLOSE_CODES.unsupported_version,
  CLOSE_CODES.unauthorised,
  CLOSE_CODES.removed,
  CLOSE_CODES.room_full,
  CLOSE_CODES.room_closed, // a rejoin finds no room (or one that refuses joins: closed)
  CLOSE_CODES.replaced, // another connection resumed this identity: reconnecting would take it back
]);

/**
 * Most often an observer or instructor acks, ms. A watcher's deltas are based on its previous
 * frame (SPEC §1.6), so its acks only time the round trip: acking each of 30 frames a second
 * made a hundred observers 3,000 messages a second for the server to read (SPEC §6.7).
 */
export const WATCHER_ACK_INTERVAL_MS = 250;

/**
 * Most `moved` answers (SPEC §1.7) followed in a row without a welcome; then the connection
 * waits as before any reconnect and starts again from its own URL.
 */
export const MAX_MOVES = 4;

export const STATES = Object.freeze(['idle', 'connecting', 'joining', 'live', 'reconnecting', 'closed']);

export class Connection {
  /**
   * @param {{url: string, room: string, role: string, credentials: string, name: string,
   *          pingIntervalMs?: number, WebSocketImpl?: typeof WebSocket, now?: () => number}} options
   */
  constructor(options) {
    this.options = { pingIntervalMs: 1000, ...options };
    this.url = options.url; // where the next connect goes: options.url, or where a room moved
    this.moves = 0; // moved answers followed since the last welcome
    this._movedTo = undefined; // the location of the last moved error on this socket
    this.WebSocketImpl = options.WebSocketImpl ?? globalThis.WebSocket;
    this.now = options.now ?? (() => performance.now());
    this.state = 'idle';
    this.seq = 0;
    this.ws = null;
    this.listeners = new Map();
    this.rttMs = null;
    this.attempt = 0;
    this.connects = 0; // welcomes received (1 + reconnects)
    this.closeInfo = null; // {code, reason} of the last close
    this.resumeToken = null; // from the last welcome (SPEC §6.1)
    this.bytesIn = 0;
    this.framesIn = 0;
    this._pingTimer = null;
    this._retryTimer = null;
    this._stopped = false;
    this._lastAckMs = -Infinity;
  }

  on(type, fn) {
    if (!this.listeners.has(type)) this.listeners.set(type, []);
    this.listeners.get(type).push(fn);
    return this;
  }

  emit(type, value) {
    for (const fn of this.listeners.get(type) ?? []) fn(value);
  }

  _setState(state) {
    if (state === this.state) return;
    this.state = state;
    this.emit('state', state);
  }

  open() {
    this._stopped = false;
    this._connect();
    return this;
  }

  /** Leave for good: a normal close (the others get a `roster` with this user left, reason `left`). */
  close() {
    this._stopped = true;
    clearTimeout(this._retryTimer);
    this._stopPings();
    if (this.ws) this.ws.close(1000, 'bye');
    this._setState('closed');
  }

  /** Drop the socket as a network failure would (tests): the connection comes back by itself. */
  drop() {
    if (this.ws) this.ws.close(3000, 'dropped'); // not 1000: the server keeps us resumable
  }

  _connect() {
    this._setState(this.connects === 0 ? 'connecting' : 'reconnecting');
    const ws = new this.WebSocketImpl(this.url);
    this._movedTo = undefined;
    ws.binaryType = 'arraybuffer';
    this.ws = ws;
    ws.onopen = () => {
      this._setState('joining');
      const { room, role, credentials, name } = this.options;
      this._sendNow({
        type: 'join',
        seq: this._nextSeq(),
        room,
        role,
        credentials,
        protocol: PROTOCOL_VERSION,
        client: name,
        resume_token: this.resumeToken ?? undefined,
      });
    };
    ws.onmessage = (event) => this._receive(event.data);
    ws.onclose = (event) => {
      if (this.ws !== ws) return;
      this.ws = null;
      this._stopPings();
      const final = this._stopped || FINAL.has(event.code);
      this.closeInfo = { code: event.code, reason: event.reason, final };
      this.emit('close', this.closeInfo);
      if (final) {
        this._setState('closed');
        return;
      }
      this._setState('reconnecting');
      const follow = event.code === CLOSE_CODES.moved && this.moves < MAX_MOVES;
      this.moves = follow ? this.moves + 1 : 0;
      // SPEC §1.7: to the server that serves the room; otherwise back where we started (the
      // server we were moved to may be the one that stopped).
      this.url = follow && this._movedTo ? this._movedTo : this.options.url;
      const delay = follow && this._movedTo ? 0 : Math.min(250 * 2 ** this.attempt, 5000);
      if (delay > 0) this.attempt++;
      this._retryTimer = setTimeout(() => this._connect(), delay);
    };
    ws.onerror = () => {}; // a close follows
  }

  _receive(data) {
    if (typeof data === 'string') {
      this.bytesIn += data.length;
      let message;
      try {
        message = decodeControl(data, 'server');
      } catch (error) {
        this.emit('protocol_error', error);
        return;
      }
      if (message.type === 'error' && message.code === 'moved') this._movedTo = message.location;
      if (message.type === 'pong') {
        this.rttMs = this.now() - message.time_s * 1000;
        this.emit('rtt', this.rttMs);
      }
      this.emit('message', message);
      return;
    }
    this.bytesIn += data.byteLength;
    const received = this.now();
    let frame;
    try {
      frame = decodeBinary(data);
      frame.decodeMs = this.now() - received;
      frame.bytes = data; // the message itself (benchmarks re-decode it)
    } catch (error) {
      // SPEC §9.2: a client SHOULD close on a state frame it cannot decode, then rejoin.
      this.emit('protocol_error', error);
      this.ws?.close(CLOSE_CODES.protocol_error, error.code);
      return;
    }
    if (frame.kind === 'welcome') {
      this.resumeToken = frame.welcome.resume_token;
      this.attempt = 0;
      this.moves = 0;
      this.connects++;
      this._setState('live');
      this._startPings();
      this.emit('welcome', frame);
      return;
    }
    this.framesIn++;
    frame.receivedMs = received;
    this.emit('frame', frame);
  }

  /**
   * Cumulative ack of the latest state frame applied (SPEC §6.7): every frame for a trainee,
   * whose deltas the server bases on its acks; at most every WATCHER_ACK_INTERVAL_MS for a
   * watcher, unless ``urgent`` (a frame it could not apply: the server learns what it holds).
   */
  ack(frameSeq, { urgent = false } = {}) {
    if (frameSeq < 1 || this.state !== 'live') return;
    const now = this.now();
    const watcher = this.options.role !== 'trainee';
    if (watcher && !urgent && now - this._lastAckMs < WATCHER_ACK_INTERVAL_MS) return;
    this._lastAckMs = now;
    this.send({ type: 'ack', frame: frameSeq });
  }

  /** Send a request (a plain object without seq); returns its seq, or null when not live. */
  send(message) {
    if (this.state !== 'live' || !this.ws || this.ws.readyState > 1) return null; // > OPEN: closing, its close follows
    const seq = this._nextSeq();
    this._sendNow({ ...message, seq, type: message.type });
    return seq;
  }

  _sendNow(message) {
    const { type, seq, ...rest } = message;
    this.ws.send(encodeControl({ type, seq, ...rest }));
  }

  _nextSeq() {
    this.seq = (this.seq + 1) >>> 0;
    return this.seq;
  }

  _startPings() {
    this._stopPings();
    const ping = () => this.send({ type: 'ping', time_s: this.now() / 1000 });
    ping();
    this._pingTimer = setInterval(ping, this.options.pingIntervalMs);
  }

  _stopPings() {
    clearInterval(this._pingTimer);
    this._pingTimer = null;
  }
}

/** The server's WebSocket URL for a page served by it (SPEC §1.1: the server's `/ws`). */
export function socketUrl(location = globalThis.location, path = '/ws') {
  const scheme = location.protocol === 'https:' ? 'wss:' : 'ws:';
  return `${scheme}//${location.host}${path}`;
}
