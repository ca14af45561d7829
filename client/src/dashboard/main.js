// The instructor dashboard: the rooms the token manages (rooms-panel.js), and in one room a live
// read-only 3D view, the users' table, charts of the server's figures, the event log and the
// instructor's commands. Joins the room as an instructor (or an observer: no commands).
import { installHooks } from '../app/hooks.js';
import { Session } from '../app/session.js';
import { Marks } from '../render/marks.js';
import { Viewport } from '../render/viewport.js';
import { Hud } from '../ui/hud.js';
import { joinParams } from '../ui/join.js';
import { endingOf } from '../ui/status.js';
import { escapeHtml } from '../ui/users.js';
import { Charts } from './charts.js';
import { Commands } from './commands.js';
import { confirmAction } from './confirm.js';
import { PeopleTable } from './people.js';
import { RoomsPanel } from './rooms-panel.js';

const POLL_MS = 2000;
const $ = (id) => document.getElementById(id);

/** The people table's buttons: release at once, remove after a confirmation. */
async function act(state, { type, user, name }) {
  if (type === 'remove_user') {
    const yes = await confirmAction({
      title: `Remove ${name} from the room?`,
      text: 'Their connection closes and the page tells them the instructor removed them.',
      yes: 'Remove',
    });
    if (!yes) return;
  }
  state.emit({ type, user });
}

function renderLog(session) {
  const log = $('log');
  const events = session.room.events;
  if (log.dataset.count === String(events.length) && log.dataset.last === String(events.at(-1)?.time)) return;
  log.dataset.count = String(events.length);
  log.dataset.last = String(events.at(-1)?.time);
  log.innerHTML = events
    .slice()
    .reverse()
    .map((e) => `<div data-kind="${e.kind}">${new Date(e.time).toLocaleTimeString()} ${escapeHtml(e.text)}</div>`)
    .join('');
}

function renderFigures(session) {
  const s = session.room.stats;
  if (!s) return;
  const html = `<span>tick ${s.tick}</span><span>t ${s.time_s.toFixed(2)} s</span><span>tick ${s.tick_ms.toFixed(3)} ms</span>
    <span>${s.physics_hz.toFixed(0)} Hz</span><span>${s.active_nodes} active nodes</span><span>${s.bytes_out_per_s.toFixed(0)} B/s out</span>`;
  if ($('figures').innerHTML !== html) $('figures').innerHTML = html;
}

function watch(join, state) {
  state.session?.connection.close();
  state.selected = join.room;
  $('room-title').textContent = `Room ${join.room} (${join.role})`;
  const session = new Session(join);
  state.session = session;
  state.charts.clear();
  state.people?.body.replaceChildren();
  state.people = new PeopleTable($('users-table'), (action) => act(state, action));
  const emit = (command) => {
    session.send(command);
    session.room.log('command', `sent ${command.type}${command.user ? ` ${command.user}` : ''}`);
  };
  if (!state.commands) state.commands = new Commands($('commands'), (c) => state.emit(c));
  state.emit = emit;
  $('commands').hidden = join.role !== 'instructor';
  session.on((type, value) => {
    if (type === 'welcome') state.viewport.setTissue(value);
    if (type === 'welcome') state.commands.setOrgan(value);
    if (type === 'state') state.hud.state(value);
    if (type === 'message' && value.type === 'stats') state.charts.push(value);
    if (type === 'message' && value.type === 'stats') state.commands.stats(value);
    if (type === 'message' && (value.type === 'room_changed' || value.type === 'error')) {
      state.hud.notice(
        value.type === 'error' ? `${value.code}: ${value.message}` : `${value.change}`,
        value.type === 'error' ? 'warn' : 'info',
      );
    }
    if (type === 'message' && value.type === 'error') state.lastError = value;
    if (type === 'close' && value.final) {
      const end = endingOf(value, state.lastError); // what happened and what to do (SPEC §9.2)
      state.hud.notice(`${end.title} (${value.code}). ${end.text} ${end.todo}`, 'error');
    }
  });
  if (state.marks) state.marks.sources.room = session.room;
  else
    state.marks = new Marks(state.viewport, $('labels'), { room: session.room, target: () => null, allForces: true });
  installHooks({ session, viewport: state.viewport, hud: state.hud, rates: state.rates });
  window.__softroom.charts = state.charts;
  window.__softroom.dashboard = state;
  session.open();
}

function main() {
  const state = {
    rooms: null,
    selected: null,
    session: null,
    commands: null,
    emit: () => {},
    viewport: new Viewport($('view3d')),
    hud: null,
    charts: new Charts($('charts')),
    rates: { fps: 0, renders: 0, states: 0 },
  };
  state.hud = new Hud($('hud'), { gauge: false });
  state.viewport.canvas.style.position = 'absolute';
  const params = joinParams();
  const form = $('enter');
  if (params.room) form.room.value = params.room;
  if (params.role) form.role.value = params.role;
  if (params.credentials) form.credentials.value = params.credentials;
  // Without a name in the link, the role chosen names the user: an observer is not an instructor.
  const suffix = Math.random().toString(36).slice(2, 6);
  form.addEventListener('submit', (event) => {
    event.preventDefault();
    const role = form.role.value;
    const name = params.name ?? `${role}-${suffix}`;
    watch({ room: form.room.value, role, credentials: form.credentials.value, name }, state);
  });
  state.rooms = new RoomsPanel($('rooms-panel'), {
    token: () => form.credentials.value,
    selected: () => form.room.value || null,
    select: (room) => {
      form.room.value = room;
      state.rooms.render();
    },
    open: (room) => {
      form.room.value = room;
      form.role.value = 'instructor';
      form.requestSubmit();
    },
  });
  window.__softroom = { dashboard: state, charts: state.charts };
  state.rooms.refresh();
  setInterval(() => state.rooms.refresh(), POLL_MS);
  let last = { t: performance.now(), frames: 0, renders: 0 };
  setInterval(() => {
    const now = performance.now();
    const dt = (now - last.t) / 1000;
    state.rates.fps = (state.viewport.frames - last.frames) / dt;
    state.rates.renders = (state.viewport.renders - last.renders) / dt;
    last = { t: now, frames: state.viewport.frames, renders: state.viewport.renders };
    const session = state.session;
    if (!session) return;
    state.hud.set('fps', state.rates.fps.toFixed(0));
    state.hud.set('rps', state.rates.renders.toFixed(0));
    state.hud.set('scale', state.viewport.renderScale.toFixed(2));
    state.hud.set('rtt', session.connection.rttMs === null ? '–' : session.connection.rttMs.toFixed(1));
    state.hud.set('tick', String(session.tissue?.tick ?? '–'));
    state.hud.set('room', `room ${session.room.room ?? ''}`);
    state.people.update(session.room);
    renderLog(session);
    renderFigures(session);
    if (session.room.settings && state.commands) state.commands.settings(session.room.settings);
  }, 250);
  if (params.room && params.credentials != null) form.requestSubmit();
}

main();
