// A room's recorded sessions in the dashboard's left panel (sessions-model.js makes the rows):
// per session when, how long, its state and trainees, a Replay button (the dashboard opens it
// as a replay room) and its report's downloads (fetched with the token, saved as files).
import { escapeHtml } from '../ui/users.js';
import { sessionRows } from './sessions-model.js';

/** Save a Blob as a file named `filename` (the browser's download). */
export function saveBlob(blob, filename) {
  const url = URL.createObjectURL(blob);
  const a = document.createElement('a');
  a.href = url;
  a.download = filename;
  document.body.appendChild(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 0);
}

function rowHtml(row) {
  const who = row.trainees.length ? ` · ${row.trainees.map(escapeHtml).join(', ')}` : '';
  const reports = row.reports
    .map(
      (r) =>
        `<button type="button" data-report="${r.kind}" title="download ${escapeHtml(r.filename)}">${r.label}</button>`,
    )
    .join('');
  return `<li data-session="${escapeHtml(row.id)}" data-state="${row.state}">
    <div>${escapeHtml(row.when || row.id)} · ${escapeHtml(row.duration)} <span class="room-state">${escapeHtml(row.stateText)}</span></div>
    <small>${escapeHtml(row.id)}${who}</small>
    <div class="room-actions"><button type="button" data-act="replay">Replay</button>${reports}</div></li>`;
}

export class SessionsPanel {
  /**
   * @param {HTMLElement} element filled here
   * @param {{api: () => import('./rooms-api.js').RoomsApi, replay: (row: object) => void}} hooks
   */
  constructor(element, hooks) {
    this.element = element;
    this.hooks = hooks;
    this.room = null;
    this.rows = [];
    element.hidden = true;
    element.innerHTML = `<h3 data-k="title"></h3><p class="error" data-k="error" role="alert"></p>
      <ul class="sessions" data-k="list"></ul><div class="row"><button type="button" data-act="refresh">Refresh</button>
      <button type="button" data-act="hide">Done</button></div>`;
    this.k = Object.fromEntries([...element.querySelectorAll('[data-k]')].map((e) => [e.dataset.k, e]));
    element.addEventListener('click', (event) => this._click(event));
  }

  _click(event) {
    const act = event.target.closest('[data-act]')?.dataset.act;
    if (act === 'hide') return this.show(null);
    if (act === 'refresh') return this.refresh();
    const id = event.target.closest('[data-session]')?.dataset.session;
    const row = this.rows.find((r) => r.id === id);
    if (!row) return;
    if (act === 'replay') this.hooks.replay(row);
    const kind = event.target.closest('[data-report]')?.dataset.report;
    if (kind) this.download(row.reports.find((r) => r.kind === kind));
  }

  /** List `room`'s sessions (null: hide the list). */
  async show(room) {
    this.room = room;
    this.element.hidden = room === null;
    if (room === null) return;
    this.k.title.textContent = `Sessions of ${room}`;
    await this.refresh();
  }

  async refresh() {
    const room = this.room;
    if (room === null) return;
    const answer = await this.hooks.api().sessions(room);
    if (room !== this.room) return;
    this.k.error.textContent = answer.ok ? '' : answer.problem;
    this.rows = answer.ok ? sessionRows(answer.data) : [];
    this.k.list.innerHTML = this.rows.map(rowHtml).join('') || '<li>no sessions recorded yet</li>';
  }

  async download(report) {
    const file = await this.hooks.api().download(report.path, report.filename);
    this.k.error.textContent = file.ok ? '' : `${report.label}: ${file.problem}`;
    if (file.ok) saveBlob(file.blob, file.filename);
  }
}
