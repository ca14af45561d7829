// A room's recorded sessions as the dashboard lists them (GET /api/rooms/{room}/sessions), the
// downloads of one session's report (GET /api/sessions/{session}/report…), and the replay
// room's join from POST /api/sessions/{session}/replay. No DOM.

/** The report's downloads: what each is, its path under the session, the file it saves as. */
export const REPORTS = Object.freeze([
  { kind: 'html', label: 'Report', suffix: 'report', ext: 'html' },
  { kind: 'csv', label: 'CSV', suffix: 'report.csv', ext: 'csv' },
  { kind: 'json', label: 'JSON', suffix: 'report.json', ext: 'json' },
  { kind: 'xapi', label: 'xAPI', suffix: 'xapi.json', ext: 'xapi.json' },
]);

const sessionPath = (id) => `/api/sessions/${encodeURIComponent(id)}`;

/** Seconds as a short duration: 42 s, 3 min 05 s, 1 h 02 min. */
export function formatDuration(seconds) {
  if (!Number.isFinite(seconds) || seconds < 0) return '–';
  const s = Math.round(seconds);
  if (s < 60) return `${s} s`;
  if (s < 3600) return `${Math.floor(s / 60)} min ${String(s % 60).padStart(2, '0')} s`;
  return `${Math.floor(s / 3600)} h ${String(Math.floor((s % 3600) / 60)).padStart(2, '0')} min`;
}

/** A time the server gives (epoch seconds or an ISO text) as local date and time, or ''. */
export function formatWhen(when) {
  if (when === null || when === undefined || when === '') return '';
  const date = typeof when === 'number' ? new Date(when * 1000) : new Date(when);
  if (Number.isNaN(date.getTime())) return String(when);
  const pad = (n) => String(n).padStart(2, '0');
  return `${date.getFullYear()}-${pad(date.getMonth() + 1)}-${pad(date.getDate())} ${pad(date.getHours())}:${pad(date.getMinutes())}`;
}

/**
 * One session's row: its id, when, how long, its state — `recording` (its room records it
 * now), `complete` or `truncated` (never ended: its server was killed) — and its trainees' names.
 */
export function sessionRow(s) {
  const id = s.session ?? s.id;
  const ended = s.ended_at !== null && s.ended_at !== undefined;
  let state = s.complete || ended ? 'complete' : 'recording';
  if (s.live) state = 'recording';
  else if (s.truncated) state = 'truncated';
  const trainees = (s.trainees ?? []).map((t) => (typeof t === 'string' ? t : (t.name ?? `user ${t.user}`)));
  return {
    id,
    when: formatWhen(s.started_at),
    duration: formatDuration(s.duration_s),
    state,
    stateText: state === 'truncated' ? 'truncated: the server stopped mid-session' : state,
    trainees,
    replayable: true,
    reports: REPORTS.map((r) => ({ ...r, path: `${sessionPath(id)}/${r.suffix}`, filename: `${id}.${r.ext}` })),
  };
}

/** The rows, newest first as the server lists them. */
export function sessionRows(list) {
  return (list ?? []).map(sessionRow);
}

/** The file name a download's Content-Disposition names, else `fallback`. */
export function dispositionName(header, fallback) {
  const star = /filename\*=UTF-8''([^;]+)/i.exec(header ?? '');
  if (star) return decodeURIComponent(star[1]);
  const plain = /filename="?([^";]+)"?/i.exec(header ?? '');
  return plain ? plain[1] : fallback;
}

/**
 * The replay room to join from POST …/replay's answer ({room, credentials | token | pass}):
 * joined as an instructor; a clear error when the answer lacks either.
 */
export function replayJoin(answer) {
  const room = answer?.room;
  const credentials = answer?.credentials ?? answer?.token ?? answer?.pass;
  if (typeof room !== 'string' || !room) throw new Error('the replay answer names no room');
  if (typeof credentials !== 'string' || !credentials) throw new Error('the replay answer carries no credential');
  return { room, credentials, role: answer.role ?? 'instructor' };
}
