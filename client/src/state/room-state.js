// The room as the control messages describe it (SPEC §7): who is here, who holds what, the
// forces, the settings and the server's figures. A plain object updated by `handle(message)`;
// it never touches the network or the scene (they read it).

const MAX_EVENTS = 200;
const MANY = 3; // more joins or leaves in one roster than this are logged as a count
/** Breaches kept (SPEC §7.11 `force_breach`): the newest, for the log and the timeline. */
export const MAX_BREACHES = 1000;

/** A user's colour: a hue per id, well spread (golden angle), as a CSS hsl() string and 0xRRGGBB. */
export function userColour(user) {
  const hue = (user * 137.508) % 360;
  return { css: `hsl(${hue.toFixed(1)} 80% 55%)`, hex: hslToHex(hue / 360, 0.8, 0.55) };
}

function hslToHex(h, s, l) {
  const f = (n) => {
    const k = (n + h * 12) % 12;
    const a = s * Math.min(l, 1 - l);
    return Math.round(255 * (l - a * Math.max(-1, Math.min(k - 3, 9 - k, 1))));
  };
  return (f(0) << 16) | (f(8) << 8) | f(4);
}

export class RoomState {
  constructor() {
    this.clear();
  }

  /** Forget everything (a new welcome follows). */
  clear() {
    this.self = null; // my client id
    this.room = null;
    this.role = null;
    this.settings = null;
    this.organ = null; // the welcome's {name, kind} (SPEC §7.1)
    this.users = new Map(); // id → {user, name, role, grab: node|null, force: [3]|null, latency_ms, bytes_per_s, frame_lag}
    this.lockHolder = new Map(); // node → user
    this.stats = null;
    this.events = [];
    this.lastRefusal = null; // {code, holder, holderName, node, message}
    this.breaches = []; // force_breach messages, oldest first
    this.replay = null; // the last `replay` event (SPEC §7.12): a replay room's position, or null
    this.version = 0;
  }

  /** The welcome (SPEC §7.1): me and the others. */
  welcome(message, myName) {
    this.clear();
    this.self = message.client_id;
    this.room = message.room;
    this.role = message.role;
    this.settings = message.settings;
    this.organ = message.organ;
    this._addUser({ user: message.client_id, name: myName, role: message.role });
    for (const u of message.users) this._addUser(u);
    this.log('welcome', `joined ${message.room} as ${message.role} (id ${message.client_id})`);
  }

  _addUser({ user, name, role }) {
    const old = this.users.get(user);
    this.users.set(user, {
      user,
      name,
      role,
      grab: null,
      grabKnown: false,
      force: null,
      latency_ms: null,
      bytes_per_s: null,
      frame_lag: null,
      ...(old ?? {}),
      ...{ name, role },
    });
  }

  _roster(joined, left) {
    for (const u of joined) this._addUser(u);
    const gone = left.map((g) => `${this.name(g.user)} left (${g.reason})`);
    for (const g of left) {
      this.users.delete(g.user);
      for (const [node, holder] of this.lockHolder) if (holder === g.user) this.lockHolder.delete(node);
    }
    // A class joining at once is one line, not one a user (MAX_EVENTS would drop the rest).
    const came = joined.map((u) => `${u.name} (${u.role}) joined`);
    if (came.length > MANY) this.log('roster', `${came.length} users joined`);
    else for (const text of came) this.log('roster', text);
    if (gone.length > MANY) this.log('roster', `${gone.length} users left`);
    else for (const text of gone) this.log('roster', text);
  }

  name(user) {
    // User 0 is no one's: the server itself (a replay room's changes as it plays them).
    return this.users.get(user)?.name ?? (user === 0 ? 'the server' : `user ${user}`);
  }

  log(kind, text) {
    this.events.push({ time: Date.now(), kind, text });
    if (this.events.length > MAX_EVENTS) this.events.splice(0, this.events.length - MAX_EVENTS);
  }

  /** A decoded server control message; returns it for chaining. */
  handle(m) {
    this.version++;
    switch (m.type) {
      case 'roster': // SPEC §7.5: who joined, then who left, since we were last told
        this._roster(m.joined, m.left);
        break;
      case 'grab_granted': {
        const u = this.users.get(m.user);
        if (u) Object.assign(u, { grab: m.node, grabKnown: true });
        this.lockHolder.set(m.node, m.user);
        this.log(m.type, `${this.name(m.user)} grabbed node ${m.node}`);
        break;
      }
      case 'grab_refused': {
        const holder = m.holder ?? null; // SPEC §7.6: node_locked names the lock's holder
        if (m.user === this.self) this.lastRefusal = { code: m.code, seq: m.seq, holder, message: m.code };
        const by = holder !== null ? ` (held by ${this.name(holder)})` : '';
        this.log(m.type, `${this.name(m.user)}'s grab refused: ${m.code}${by}`);
        break;
      }
      case 'grab_ended': {
        const u = this.users.get(m.user);
        if (u) {
          if (u.grab !== null && this.lockHolder.get(u.grab) === m.user) this.lockHolder.delete(u.grab);
          Object.assign(u, { grab: null, grabKnown: true, force: null });
        }
        this.log(m.type, `${this.name(m.user)} let go (${m.reason})`);
        break;
      }
      case 'lock':
        for (const node of m.nodes) {
          if (m.held) this.lockHolder.set(node, m.user);
          else if (this.lockHolder.get(node) === m.user) this.lockHolder.delete(node);
        }
        break;
      case 'force': {
        const u = this.users.get(m.user);
        if (u && u.grab !== null) u.force = m.force_n;
        break;
      }
      case 'forces': // everyone's, for observers and instructors (SPEC §7.9)
        for (const { user, force_n } of m.forces) {
          const u = this.users.get(user);
          if (u && u.grab !== null) u.force = force_n;
        }
        break;
      case 'room_changed':
        this.settings = m.settings;
        this.log(m.type, `${this.name(m.user)}: ${m.change} (tick ${m.tick})`);
        break;
      case 'stats':
        this.stats = m;
        for (const c of m.clients) {
          const u = this.users.get(c.user);
          if (u) Object.assign(u, { latency_ms: c.latency_ms, bytes_per_s: c.bytes_per_s, frame_lag: c.frame_lag });
        }
        break;
      case 'force_breach':
        this.breaches.push(m);
        if (this.breaches.length > MAX_BREACHES) this.breaches.shift();
        this.log(m.type, `${this.name(m.user)} over the ${m.level} limit: ${m.force_n.toFixed(2)} N (tick ${m.tick})`);
        break;
      case 'replay':
        this.replay = m;
        break;
      case 'error':
        if (m.code === 'node_locked' && this.lastRefusal && this.lastRefusal.seq === m.seq) {
          this.lastRefusal.message = m.message;
        }
        this.log(m.type, `${m.code}: ${m.message}`);
        break;
      default:
        break;
    }
    return m;
  }

  /**
   * The grabs in force when I joined: the welcome lists the users but not what they hold, so
   * a late joiner takes them from REST (`GET /api/rooms/{room}` users' `grab_node`) for every
   * user no grab event has told us about yet.
   */
  seedGrabs(restUsers) {
    for (const r of restUsers) {
      const u = this.users.get(r.user);
      if (!u || u.grabKnown || r.grab_node == null) continue;
      u.grab = r.grab_node;
      if (!this.lockHolder.has(r.grab_node)) this.lockHolder.set(r.grab_node, r.user);
      this.version++;
    }
  }

  /** Who holds `node` (a user id) or null. */
  holderOf(node) {
    return this.lockHolder.get(node) ?? null;
  }

  /** Text for my last refused grab: "held by Ana" when someone holds it. */
  refusalText(node = null) {
    const r = this.lastRefusal;
    if (!r) return '';
    const holder = r.holder ?? (node !== null ? this.holderOf(node) : null);
    if (r.code === 'node_locked' && holder !== null) return `grab refused: held by ${this.name(holder)}`;
    return `grab refused: ${r.code}`;
  }
}
