// The replay's controls on the dashboard (replay-model.js computes what they show and send):
// play/pause, speed 0.25–8×, a scrub bar over a timeline of each trainee's grasps, attempts
// and breaches (click or drag to seek), follow one trainee, the recording's hash status (a
// mismatch in red, never hidden), the session's assessment per trainee (summary-table.js) and
// the session report's downloads.
import { userColour } from '../state/room-state.js';
import { escapeHtml } from '../ui/users.js';
import { renderSummary } from './summary-table.js';
import { replayJoin } from '../dashboard/sessions-model.js';
import {
  followPoint,
  fractionOf,
  hashStatus,
  playCommand,
  positionText,
  SPEEDS,
  seekCommand,
  speedCommand,
  tickAt,
  timelineTracks,
} from './replay-model.js';

const SCRUB_STEPS = 1000;
const TRACK_H = 18;
/** The names' column, a fraction of the timeline's width (positions are in %, so it scales). */
const LABEL_F = 0.12;

const TEMPLATE = `<h2 data-k="title">Replay</h2>
  <div class="replay-controls">
    <button type="button" data-act="play" data-k="play">Play</button>
    <label>speed <select name="speed" data-k="speed">${SPEEDS.map((s) => `<option value="${s}"${s === 1 ? ' selected' : ''}>${s}×</option>`).join('')}</select></label>
    <label>follow <select name="follow" data-k="follow"><option value="">nobody</option></select></label>
    <span class="replay-position" data-k="position">waiting for the replay…</span>
  </div>
  <input type="range" class="scrub" data-k="scrub" min="0" max="${SCRUB_STEPS}" step="1" value="0" aria-label="replay position">
  <svg class="timeline" data-k="timeline" width="100%" height="${TRACK_H}" role="img" aria-label="each trainee's grasps and breaches"></svg>
  <p class="hash" data-k="hash" data-status="unchecked"></p>
  <p class="warn" data-k="warning" role="status"></p>
  <div class="replay-summary" data-k="summary"></div>
  <div class="room-actions" data-k="reports"></div>
  <p class="error" data-k="error" role="alert"></p>`;

export class ReplayPanel {
  /**
   * @param {HTMLElement} element the panel (filled here; hidden until open())
   * @param {{api: () => import('../dashboard/rooms-api.js').RoomsApi, send: (command: object) => void,
   *   download: (report: object) => void, watch: (join: object, row: object) => void,
   *   loaded: (assessment: object) => void}} hooks
   *   watch: join the replay room; loaded: the session's assessment arrived
   */
  constructor(element, hooks) {
    this.element = element;
    this.hooks = hooks;
    this.assessment = null;
    this.replay = null;
    this.follow = null; // the followed trainee's id
    this.scrubbing = false;
    this.drawn = '';
    element.innerHTML = TEMPLATE;
    element.hidden = true;
    this.k = Object.fromEntries([...element.querySelectorAll('[data-k]')].map((e) => [e.dataset.k, e]));
    this._listen();
  }

  _listen() {
    const { play, speed, follow, scrub, timeline, reports } = this.k;
    play.addEventListener('click', () => this._send(() => playCommand(this.replay)));
    speed.addEventListener('change', () => this._send(() => speedCommand(speed.value)));
    follow.addEventListener('change', () => {
      this.follow = follow.value === '' ? null : Number(follow.value);
    });
    scrub.addEventListener('pointerdown', () => {
      this.scrubbing = true;
    });
    scrub.addEventListener('input', () => {
      this.scrubbing = true;
      if (this.replay) this._position(tickAt(scrub.value / SCRUB_STEPS, this.replay));
    });
    scrub.addEventListener('change', () => {
      this.scrubbing = false;
      this.seekFraction(scrub.value / SCRUB_STEPS);
    });
    timeline.addEventListener('click', (event) => {
      const box = timeline.getBoundingClientRect();
      const f = (event.clientX - box.left) / box.width;
      if (f >= LABEL_F) this.seekFraction((f - LABEL_F) / (1 - LABEL_F));
    });
    reports.addEventListener('click', (event) => {
      const kind = event.target.closest('[data-report]')?.dataset.report;
      const report = this.row?.reports.find((r) => r.kind === kind);
      if (report) this.hooks.download(report);
    });
  }

  _send(make) {
    try {
      this.k.error.textContent = '';
      this.hooks.send(make());
    } catch (error) {
      this.k.error.textContent = error.message; // a value out of range, said here (SPEC §9.3)
    }
  }

  /** Seek to `fraction` (0..1) of the recording. */
  seekFraction(fraction) {
    if (this.replay) this._send(() => seekCommand(tickAt(fraction, this.replay), this.replay));
  }

  /** Show the panel for a session's row (sessions-model.js sessionRow). */
  open(row) {
    this.row = row;
    this.assessment = null;
    this.replay = null;
    this.follow = null;
    this.drawn = '';
    this.element.hidden = false;
    this.k.title.textContent = `Replay of ${row.id}${row.when ? ` (${row.when})` : ''}`;
    this.k.reports.innerHTML = row.reports
      .map((r) => `<button type="button" data-report="${r.kind}">Download ${r.label}</button>`)
      .join('');
    this.k.follow.value = '';
    this.k.warning.textContent = '';
    this.k.error.textContent = '';
    renderSummary(this.k.summary, null);
  }

  /**
   * Open a session's replay (POST /api/sessions/{id}/replay), join its room, then fetch the
   * session's assessment for the timeline and the whole force curves (without it the charts
   * fill as the replay plays).
   */
  async start(row) {
    const api = this.hooks.api();
    this.open(row);
    this.k.position.textContent = 'opening the replay…';
    const answer = await api.openReplay(row.id);
    if (!answer.ok) {
      this.k.position.textContent = '';
      this.k.error.textContent = `the replay did not open: ${answer.problem}`;
      return false;
    }
    let join;
    try {
      join = replayJoin(answer.data);
    } catch (error) {
      this.k.error.textContent = error.message;
      return false;
    }
    // Another engine recorded it: its hashes may not match (the hash line says where).
    this.k.warning.textContent = answer.data.warning ?? '';
    this.hooks.watch(join, row);
    const assessment = await api.assessment(row.id);
    if (this.row !== row) return true;
    if (assessment.ok && assessment.data) {
      this.setAssessment(assessment.data);
      this.hooks.loaded(assessment.data);
    } else this.k.error.textContent = `no assessment for the timeline yet: ${assessment.problem}`;
    return true;
  }

  /** Keep the camera on the followed trainee's grab. */
  followCamera(room, tissue, viewport) {
    const point = this.follow === null ? null : followPoint(room, tissue, this.follow);
    if (point) viewport.follow(point[0], point[1], point[2]);
  }

  close() {
    this.element.hidden = true;
    this.row = null;
    this.replay = null;
  }

  get isOpen() {
    return !this.element.hidden;
  }

  /** The session's assessment (report.json): the timeline's tracks. */
  setAssessment(assessment) {
    this.assessment = assessment;
    this.drawn = '';
    renderSummary(this.k.summary, assessment);
  }

  _position(tick) {
    const replay = { ...this.replay, tick };
    this.k.position.textContent = positionText(replay, this.physicsHz);
  }

  /** Redraw from the room (RoomState: its `replay`, breaches, users) a few times a second. */
  update(room) {
    const replay = room.replay;
    if (!replay) return;
    this.replay = replay;
    this.physicsHz = room.settings?.physics_hz ?? 1000;
    this.k.play.textContent = replay.playing ? 'Pause' : 'Play';
    this.k.play.dataset.playing = String(replay.playing);
    if (this.k.speed.value !== String(replay.speed) && document.activeElement !== this.k.speed) {
      this.k.speed.value = String(replay.speed);
    }
    if (!this.scrubbing) {
      this.k.scrub.value = String(Math.round(fractionOf(replay.tick, replay) * SCRUB_STEPS));
      this._position(replay.tick);
    }
    const status = hashStatus(replay, this.physicsHz);
    this.k.hash.dataset.status = status.key;
    this.k.hash.dataset.truncated = String(Boolean(status.truncated));
    if (this.k.hash.textContent !== status.text) this.k.hash.textContent = status.text;
    const tracks = timelineTracks(this.assessment, room.breaches);
    this._followOptions(room);
    this._timeline(tracks, replay);
  }

  /** The trainees to follow: the session's, and any replayed user with a trainee's role. */
  trainees(room) {
    const list = timelineTracks(this.assessment, []).map((t) => ({ user: t.user, name: t.name }));
    for (const u of room.users.values())
      if (u.role === 'trainee' && !list.some((t) => t.user === u.user)) list.push({ user: u.user, name: u.name });
    return list;
  }

  _followOptions(room) {
    const trainees = this.trainees(room);
    const html = `<option value="">nobody</option>${trainees.map((t) => `<option value="${t.user}">${escapeHtml(t.name)}</option>`).join('')}`;
    if (this.k.follow.dataset.html === html) return;
    this.k.follow.dataset.html = html;
    this.k.follow.innerHTML = html;
    this.k.follow.value = this.follow === null ? '' : String(this.follow);
  }

  _timeline(tracks, replay) {
    const at = (tick) => 100 * (LABEL_F + fractionOf(tick, replay) * (1 - LABEL_F));
    const x = (tick) => `${at(tick).toFixed(2)}%`;
    const width = (from, to) => `${Math.max(at(to) - at(from), 0.1).toFixed(2)}%`;
    const key = `${tracks.map((t) => `${t.user}:${t.grasps.length}:${t.breaches.length}`).join()} ${replay.start_tick} ${replay.end_tick} ${replay.tick}`;
    if (key === this.drawn) return;
    this.drawn = key;
    const height = Math.max(tracks.length, 1) * TRACK_H;
    const rows = tracks.map((t, i) => {
      const y = i * TRACK_H;
      const colour = userColour(t.user).css;
      const name = escapeHtml(t.name);
      const grasps = t.grasps.map(
        (g) =>
          `<rect class="grasp" x="${x(g.from)}" y="${y + 3}" width="${width(g.from, g.to)}" height="${TRACK_H - 8}" fill="${colour}"><title>${name}: grasp ${g.number}</title></rect>`,
      );
      const attempts = t.attempts.map(
        (a) =>
          `<rect class="attempt" data-passed="${a.passed}" x="${x(a.from)}" y="${y + TRACK_H - 4}" width="${width(a.from, a.to)}" height="3"><title>${name}: attempt ${a.number} ${a.passed ? 'passed' : 'failed'}</title></rect>`,
      );
      const breaches = t.breaches.map(
        (b) =>
          `<rect class="breach" data-level="${b.level}" x="${x(b.tick)}" y="${y}" width="3" height="${TRACK_H}"><title>${name}: over the ${b.level} limit, ${Number(b.force_n).toFixed(2)} N</title></rect>`,
      );
      return `<g data-user="${t.user}"><text x="4" y="${y + 13}" fill="${colour}">${name}</text>${grasps.join('')}${attempts.join('')}${breaches.join('')}</g>`;
    });
    const cursor = `<line class="cursor" x1="${x(replay.tick)}" x2="${x(replay.tick)}" y1="0" y2="${height}"></line>`;
    const svg = this.k.timeline;
    svg.setAttribute('height', String(height));
    svg.innerHTML = rows.join('') + cursor;
  }
}
