// The dashboard's people: one row per user in the room (name in their colour, role, grab,
// reaction force with a sparkline of the last half minute, latency, bytes/s, frame lag) and
// the instructor's release and remove buttons. Rows are kept per user and only their cells
// change, so a button is never replaced under the instructor's pointer.
import { userColour } from '../state/room-state.js';
import { FORCE_DAMAGE_N, limitsOf } from '../ui/gauge.js';

/** Force samples kept per user (the dashboard samples 4 times a second: 30 s). */
export const HISTORY = 120;
const SPARK_W = 120;
const SPARK_H = 24;
const SVG = 'http://www.w3.org/2000/svg';

/** Each user's recent force magnitudes, N (0 while not grabbing). */
export class ForceHistory {
  constructor(size = HISTORY) {
    this.size = size;
    this.series = new Map(); // user → number[]
  }

  push(user, newtons) {
    if (!this.series.has(user)) this.series.set(user, []);
    const list = this.series.get(user);
    list.push(newtons);
    if (list.length > this.size) list.shift();
  }

  of(user) {
    return this.series.get(user) ?? [];
  }

  keep(users) {
    for (const user of this.series.keys()) if (!users.has(user)) this.series.delete(user);
  }
}

/**
 * The sparkline's polyline points for `values` in a width × height box, the scale's top at
 * `top` N (so every row's line compares); newest at the right.
 */
export function sparklinePoints(
  values,
  { width = SPARK_W, height = SPARK_H, size = HISTORY, top = FORCE_DAMAGE_N } = {},
) {
  const scale = Math.max(top, ...values);
  const x0 = width - ((values.length - 1) * width) / Math.max(size - 1, 1);
  return values
    .map((v, i) => {
      const x = x0 + (i * width) / Math.max(size - 1, 1);
      const y = height - (height * Math.min(v, scale)) / scale;
      return `${x.toFixed(1)},${y.toFixed(1)}`;
    })
    .join(' ');
}

const fmt = (v, digits = 1) => (v === null || v === undefined ? '–' : Number(v).toFixed(digits));

export class PeopleTable {
  /**
   * @param {HTMLTableSectionElement} body the table's tbody
   * @param {(action: {type: string, user: number, name: string}) => void} act a button's action
   */
  constructor(body, act) {
    this.body = body;
    this.rows = new Map(); // user → {tr, cells, line, key}
    this.history = new ForceHistory();
    this.readOnly = false; // a replay's users: nothing to release or remove
    body.addEventListener('click', (event) => {
      const button = event.target.closest('[data-act]');
      if (!button) return;
      const user = Number(button.dataset.user);
      act({ type: button.dataset.act, user, name: button.dataset.name });
    });
  }

  _row(user) {
    const tr = document.createElement('tr');
    tr.dataset.user = String(user);
    tr.innerHTML = `<td data-c="name"></td><td data-c="role"></td><td data-c="grab"></td><td data-c="force"></td>
      <td data-c="spark"><svg class="spark" width="${SPARK_W}" height="${SPARK_H}" viewBox="0 0 ${SPARK_W} ${SPARK_H}" aria-hidden="true"></svg></td>
      <td data-c="latency"></td><td data-c="bytes"></td><td data-c="lag"></td><td data-c="actions"></td>`;
    const cells = Object.fromEntries([...tr.querySelectorAll('[data-c]')].map((td) => [td.dataset.c, td]));
    const svg = cells.spark.querySelector('svg');
    const warn = document.createElementNS(SVG, 'line');
    for (const [k, v] of Object.entries({ x1: 0, x2: SPARK_W, class: 'spark-warning' })) warn.setAttribute(k, v);
    const line = document.createElementNS(SVG, 'polyline');
    line.setAttribute('class', 'spark-line');
    svg.append(warn, line);
    return { tr, cells, line, warn, limits: '', actions: '' };
  }

  /** Sample every user's force and redraw the rows (a few times a second). */
  update(room) {
    const users = new Set(room.users.keys());
    this.history.keep(users);
    for (const [id, row] of this.rows)
      if (!users.has(id)) {
        row.tr.remove();
        this.rows.delete(id);
      }
    for (const u of room.users.values()) {
      let row = this.rows.get(u.user);
      if (!row) {
        row = this._row(u.user);
        this.rows.set(u.user, row);
        this.body.appendChild(row.tr);
      }
      const newtons = u.grab !== null && u.force ? Math.hypot(...u.force) : null;
      this.history.push(u.user, newtons ?? 0);
      this._fill(row, u, room, newtons);
    }
  }

  _fill(row, u, room, newtons) {
    const me = u.user === room.self;
    const set = (cell, text) => {
      if (row.cells[cell].textContent !== text) row.cells[cell].textContent = text;
    };
    set('name', `${u.name}${me ? ' (you)' : ''}`);
    row.cells.name.style.color = userColour(u.user).css;
    set('role', u.role);
    set('grab', u.grab === null ? '–' : `node ${u.grab}`);
    set('force', newtons === null ? '–' : newtons.toFixed(3));
    // The scale tops at the room's damage limit and the dashed line is its warning limit.
    const { warningN, damageN } = limitsOf(room.settings);
    const values = this.history.of(u.user);
    row.line.setAttribute('points', sparklinePoints(values, { top: damageN }));
    const y = (SPARK_H - (SPARK_H * warningN) / Math.max(damageN, ...values)).toFixed(1);
    if (row.limits !== y) {
      row.limits = y;
      row.warn.setAttribute('y1', y);
      row.warn.setAttribute('y2', y);
    }
    set('latency', fmt(u.latency_ms));
    set('bytes', fmt(u.bytes_per_s, 0));
    set('lag', u.frame_lag === null || u.frame_lag === undefined ? '–' : String(u.frame_lag));
    const instructor = room.role === 'instructor' && !me && !this.readOnly;
    const actions = instructor ? `${u.grab === null ? '' : 'release '}remove` : '';
    if (actions !== row.actions) {
      row.actions = actions;
      row.cells.actions.replaceChildren();
      const button = (act, label) => {
        const b = document.createElement('button');
        Object.assign(b.dataset, { act, user: String(u.user), name: u.name });
        b.textContent = label;
        row.cells.actions.appendChild(b);
      };
      if (instructor && u.grab !== null) button('release_user', 'release');
      if (instructor) button('remove_user', 'remove');
    }
  }
}
