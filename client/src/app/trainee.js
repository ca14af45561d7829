// The trainee page: join, see the organ, grab and pull it with the others.
// Wiring only: input emits commands → the connection sends them; the network delivers state →
// the tissue and room states; the viewport, marks and HUD react to those states.
import { dragCommand } from '../input/commands.js';
import { GrabControls } from '../input/grab-controls.js';
import { KeyboardGrab } from '../input/keyboard-grab.js';
import { Marks } from '../render/marks.js';
import { Viewport } from '../render/viewport.js';
import { backToFormLink, showEnding } from '../ui/ending.js';
import { Hud } from '../ui/hud.js';
import { enrol, joinForm, joinLink, joinParams, randomName } from '../ui/join.js';
import { renderUsers } from '../ui/users.js';
import { installHooks } from './hooks.js';
import { Session } from './session.js';
import { TraineeNotices } from './trainee-notices.js';

const DRAG_INTERVAL_MS = 1000 / 60; // at most 60 drags per second (the server allows 200 requests/s)

/**
 * A class link: enrol the name for this person's own token, and put that token in the page's
 * fragment, so a reload joins again as the same person. A refusal shows the form again.
 */
async function enrolled(join) {
  const element = document.getElementById('join');
  for (;;) {
    try {
      const own = await enrol(join.room, join.classToken, join.name);
      globalThis.history.replaceState(
        null,
        '',
        joinLink('', '', { room: join.room, credentials: own.token, name: own.name }),
      );
      return { room: join.room, credentials: own.token, name: own.name };
    } catch (error) {
      const asking = joinForm(element, join);
      element.querySelector('.error').textContent = `could not enrol: ${error.message}`;
      join = { ...join, ...(await asking) };
    }
  }
}

async function main() {
  const params = joinParams();
  const { room, credentials, classToken } = params;
  // A class link asks the person's own name (no random one).
  let join = { room, credentials, classToken, name: params.name ?? (classToken ? '' : randomName()) };
  if (!join.room || (join.credentials == null && !(join.classToken && join.name))) {
    join = { ...join, ...(await joinForm(document.getElementById('join'), join)) };
  }
  if (!join.credentials && join.classToken) join = await enrolled(join);
  const session = new Session({ ...join, role: 'trainee' });
  const viewport = new Viewport(document.getElementById('view'));
  const hud = new Hud(document.getElementById('hud'));
  const usersList = document.getElementById('users');
  let pendingGrab = null; // {seq, node}
  const controls = new GrabControls(viewport, (command) => {
    if (command.type === 'drag') {
      // Coalesce: send the latest target at most every DRAG_INTERVAL_MS.
      lastDrag = command;
      if (!dragTimer) dragTimer = setTimeout(flushDrag, DRAG_INTERVAL_MS);
      return;
    }
    if (command.type === 'release') flushDrag();
    const seq = session.send(command);
    if (command.type === 'grab') pendingGrab = { seq, node: controls.active?.node ?? null };
  });
  let lastDrag = null;
  let dragTimer = null;
  function flushDrag() {
    clearTimeout(dragTimer);
    dragTimer = null;
    if (lastDrag && controls.active) session.send(lastDrag);
    lastDrag = null;
  }
  new Marks(viewport, document.getElementById('labels'), { room: session.room, target: () => controls.target });

  const notices = new TraineeNotices({
    session,
    hud,
    controls,
    showEnding: (ending) =>
      showEnding(document.getElementById('ending'), ending, backToFormLink(location.origin, join)),
    grab: (node) => {
      pendingGrab = { seq: session.send({ type: 'grab', node }), node };
      if (controls.target) session.send(dragCommand(controls.target));
    },
  });
  notices.pendingNode = () => pendingGrab?.node ?? null;
  new KeyboardGrab(controls, (text) => hud.notice(text, 'warn'));
  session.on((type, value) => {
    if (type === 'welcome') viewport.setTissue(value);
    notices.handle(type, value);
  });

  // Figures, a few times a second.
  let last = { t: performance.now(), frames: 0, renders: 0, states: 0 };
  setInterval(() => {
    const now = performance.now();
    const dt = (now - last.t) / 1000;
    const states = session.framesApplied;
    rates.fps = (viewport.frames - last.frames) / dt;
    rates.renders = (viewport.renders - last.renders) / dt;
    rates.states = (states - last.states) / dt;
    last = { t: now, frames: viewport.frames, renders: viewport.renders, states };
    hud.set('fps', rates.fps.toFixed(0));
    hud.set('rps', rates.renders.toFixed(0));
    hud.set('scale', viewport.renderScale.toFixed(2));
    hud.set('sps', rates.states.toFixed(0));
    const rtt = session.connection.rttMs;
    hud.set('rtt', rtt === null ? '–' : rtt.toFixed(1));
    hud.set('apply', session.lastApplyMs === null ? '–' : session.lastApplyMs.toFixed(3));
    hud.set('tick', String(session.tissue?.tick ?? '–'));
    const me = session.room.users.get(session.room.self);
    hud.gauge.show(me?.grab != null && me.force ? Math.hypot(...me.force) : null);
    renderUsers(usersList, session.room);
  }, 250);
  const rates = { fps: 0, renders: 0, states: 0 };
  installHooks({ session, viewport, controls, hud, rates });
  notices.refresh();
  session.open();
}

main();
