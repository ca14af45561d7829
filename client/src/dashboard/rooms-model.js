// The instructor's room list as data (no DOM): each room's row from GET /api/rooms, the
// invitation form checked and turned into its request, a batch's links as CSV, and a REST
// error's `detail` as one line to show (issue 18, item 5).
import { LIMITS } from '../../../protocol/js/wire/index.js';

/** The longest name an invitation may carry, in UTF-8 bytes (SPEC's max_name_bytes). */
export const MAX_NAME_BYTES = LIMITS.max_name_bytes;
/** The most names one batch may invite (the server's max_batch_invitations default). */
export const MAX_BATCH_NAMES = 500;
export const ROLES = ['trainee', 'observer', 'instructor'];

/** What a room simulates, in a few words: a phantom's name, a lattice's shape, a file's name. */
export function sourceLabel(source) {
  if (!source) return '';
  if (source.kind === 'lattice' && Array.isArray(source.shape)) return `lattice ${source.shape.join('×')}`;
  if (source.kind === 'upload') return source.filename || 'uploaded mesh';
  return source.name ?? source.kind ?? '';
}

/**
 * Where a listed room runs when the server has several workers: the worker serving it and, for
 * another worker's room (answered from what that worker published, web.summaries), how old its
 * figures are; '' for one server alone (no `worker`).
 */
export function servedText(listed) {
  if (!listed.worker) return '';
  const age = listed.figures_age_s;
  if (!(age > 0)) return `on ${listed.worker}`;
  return `on ${listed.worker}, figures ${age < 10 ? age.toFixed(1) : Math.round(age)} s old`;
}

/**
 * One row of the list for a room as GET /api/rooms lists it ({room, owner, state, source,
 * reason, info, worker, figures_age_s}); `selected` the room the dashboard watches. Actions follow the state: only an
 * open room is watched, closed or invited to; only a closed one reopens; any lists its sessions.
 */
export function roomRow(listed, selected = null) {
  const users = listed.info?.users ?? [];
  const state = listed.state ?? 'open';
  const open = state === 'open';
  return {
    room: listed.room,
    owner: listed.owner ?? '',
    state,
    stateText:
      state === 'unavailable' && listed.reason
        ? `unavailable: ${listed.reason}`
        : listed.info?.figures?.not_saved
          ? 'open, not being saved'
          : state,
    source: sourceLabel(listed.source ?? listed.info?.source),
    users: users.length,
    names: users.map((u) => u.name),
    served: servedText(listed),
    selected: listed.room === selected,
    actions: { open, close: open, reopen: state === 'closed', invite: open, sessions: true, delete: true },
  };
}

/** The rows of the whole list, in the server's order. */
export function roomRows(listed, selected = null) {
  return listed.map((r) => roomRow(r, selected));
}

/** The one room an invitation's token sees (GET /api/rooms/{room}: its describe()) as a listed room. */
export function listedFromDescribe(described) {
  return { room: described.room, state: 'open', source: described.source, reason: null, info: described };
}

const byteLength = (text) => new TextEncoder().encode(text).length;

/** The names of the form's text: one a line (or comma separated), trimmed, blanks dropped. */
export function splitNames(text) {
  return String(text ?? '')
    .split(/[\n,]/)
    .map((n) => n.trim())
    .filter(Boolean);
}

/**
 * The invitation form ({role, kind: "personal"|"class", names, expiresHours}) as the request to
 * send, or {error}: a class link needs no name; one name is one personal invitation, several
 * are a batch (POST …/invitations/batch).
 * @returns {{error: string} | {batch: boolean, body: object}}
 */
export function invitationRequest({ role, kind, names, expiresHours }) {
  if (!ROLES.includes(role)) return { error: `role must be one of ${ROLES.join(', ')}` };
  const expires = String(expiresHours ?? '').trim();
  const hours = expires === '' ? null : Number(expires);
  if (hours !== null && !(Number.isFinite(hours) && hours > 0)) {
    return { error: 'expires after must be a number of hours above 0, or empty for never' };
  }
  const timed = hours === null ? {} : { expires_in_s: hours * 3600 };
  if (kind === 'class') return { batch: false, body: { role, kind: 'class', ...timed } };
  if (kind !== 'personal') return { error: 'kind must be personal or class' };
  const list = splitNames(names);
  if (list.length === 0) return { error: 'give the person’s name (several: one a line)' };
  if (list.length > MAX_BATCH_NAMES) return { error: `at most ${MAX_BATCH_NAMES} names at once, got ${list.length}` };
  const long = list.find((n) => byteLength(n) > MAX_NAME_BYTES);
  if (long) return { error: `the name “${long.slice(0, 20)}…” is over ${MAX_NAME_BYTES} bytes` };
  const twice = list.find((n, i) => list.indexOf(n) !== i);
  if (twice) return { error: `“${twice}” is given twice` };
  if (list.length === 1) return { batch: false, body: { role, kind: 'personal', name: list[0], ...timed } };
  return { batch: true, body: { role, names: list, ...timed } };
}

const csvField = (value) => {
  const text = value == null ? '' : String(value);
  return /[",\r\n]/.test(text) ? `"${text.replaceAll('"', '""')}"` : text;
};

/** Invitations just created ({name, role, link}) as CSV: name, role, link (RFC 4180, CRLF). */
export function linksCsv(created) {
  const rows = [['name', 'role', 'link'], ...created.map((c) => [c.name ?? 'class link', c.role, c.link])];
  return `${rows.map((r) => r.map(csvField).join(',')).join('\r\n')}\r\n`;
}

/** A room's invitations (GET …/invitations) as rows: who, role, and whether it still works. */
export function invitationRows(invitations, nowS = Date.now() / 1000) {
  return invitations.map((i) => {
    const expired = i.expires_at != null && i.expires_at <= nowS;
    const status = i.revoked ? 'revoked' : expired ? 'expired' : 'active';
    const who = i.kind === 'class' ? 'class link' : (i.name ?? '');
    return { id: i.id, who, role: i.role, kind: i.kind, status, revocable: status === 'active' };
  });
}

/**
 * A failed REST answer as one line: the server's `detail` ({code, message}, or FastAPI's list of
 * validation errors), else the HTTP status.
 */
export function problemText(status, data) {
  const detail = data?.detail;
  if (detail && typeof detail === 'object' && !Array.isArray(detail) && detail.message) {
    return detail.code ? `${detail.message} (${detail.code})` : detail.message;
  }
  if (Array.isArray(detail) && detail.length) {
    return detail.map((d) => `${(d.loc ?? []).slice(1).join('.') || 'request'}: ${d.msg}`).join('; ');
  }
  if (typeof detail === 'string') return detail;
  return `the server answered HTTP ${status}`;
}
