// dashboard/rooms-model.js: the room list's rows, the invitation form's request, the links' CSV
// and a REST error's line (issue 18, item 5).
import assert from 'node:assert/strict';
import { test } from 'node:test';
import {
  invitationRequest,
  invitationRows,
  linksCsv,
  listedFromDescribe,
  MAX_NAME_BYTES,
  problemText,
  roomRow,
  roomRows,
  servedText,
  sourceLabel,
  splitNames,
} from '../src/dashboard/rooms-model.js';

const OPEN = {
  room: 'r1',
  owner: 'op',
  state: 'open',
  created_at: 1,
  reason: null,
  source: { kind: 'phantom', name: 'liver' },
  info: {
    room: 'r1',
    users: [
      { user: 1, name: 'Ana', role: 'trainee' },
      { user: 2, name: 'Bo', role: 'trainee' },
    ],
  },
}; // prettier-ignore

test('an open room: its organ, its users, and open, close, invite and delete', () => {
  const row = roomRow(OPEN, 'r1');
  assert.equal(row.source, 'liver');
  assert.equal(row.users, 2);
  assert.deepEqual(row.names, ['Ana', 'Bo']);
  assert.equal(row.selected, true);
  assert.equal(row.stateText, 'open');
  assert.deepEqual(row.actions, { open: true, close: true, reopen: false, invite: true, sessions: true, delete: true });
});

test('an open room whose state is not being saved says so (its figures: the store is away)', () => {
  const unsaved = roomRow({ ...OPEN, info: { ...OPEN.info, figures: { not_saved: true } } });
  assert.equal(unsaved.stateText, 'open, not being saved');
  assert.equal(unsaved.actions.open, true);
});

test("another worker's room says who serves it and how old its figures are; one server alone says nothing", () => {
  assert.equal(roomRow(OPEN).served, '');
  assert.equal(servedText({ ...OPEN, worker: null, figures_age_s: 0 }), '');
  assert.equal(servedText({ ...OPEN, worker: 'w0', figures_age_s: 0 }), 'on w0');
  assert.equal(roomRow({ ...OPEN, worker: 'w1', figures_age_s: 1.26 }).served, 'on w1, figures 1.3 s old');
  assert.equal(servedText({ ...OPEN, worker: 'w1', figures_age_s: 42.4 }), 'on w1, figures 42 s old');
  assert.equal(servedText({ ...OPEN, worker: 'w1', figures_age_s: null }), 'on w1');
});

test('a closed room reopens (no users, no invite); an unavailable one says why', () => {
  const closed = roomRow({ ...OPEN, state: 'closed', info: null }, 'other');
  assert.equal(closed.users, 0);
  assert.equal(closed.selected, false);
  assert.deepEqual(closed.actions, {
    open: false,
    close: false,
    reopen: true,
    invite: false,
    sessions: true,
    delete: true,
  });
  const lost = roomRow({ ...OPEN, state: 'unavailable', info: null, reason: 'its mesh file is missing' });
  assert.equal(lost.stateText, 'unavailable: its mesh file is missing');
  assert.equal(lost.actions.reopen, false);
  assert.deepEqual(
    roomRows([OPEN, { ...OPEN, room: 'r2' }]).map((r) => r.room),
    ['r1', 'r2'],
  );
});

test('sources: a lattice by its shape, an upload by its file name', () => {
  assert.equal(sourceLabel({ kind: 'lattice', shape: [8, 4, 2] }), 'lattice 8×4×2');
  assert.equal(sourceLabel({ kind: 'upload', filename: 'heart.stl' }), 'heart.stl');
  assert.equal(sourceLabel({ name: 'paper-box' }), 'paper-box');
  assert.equal(sourceLabel(undefined), '');
});

test("an invitation's one room (describe()) lists as open with its users", () => {
  const row = roomRow(listedFromDescribe(OPEN.info));
  assert.equal(row.state, 'open');
  assert.equal(row.users, 2);
});

test('one name: a personal invitation; several: a batch; a class link needs none', () => {
  assert.deepEqual(invitationRequest({ role: 'trainee', kind: 'personal', names: ' Ana ' }), {
    batch: false,
    body: { role: 'trainee', kind: 'personal', name: 'Ana' },
  });
  assert.deepEqual(
    invitationRequest({ role: 'observer', kind: 'personal', names: 'Ana\nBo, Cy\n\n', expiresHours: '2' }),
    {
      batch: true,
      body: { role: 'observer', names: ['Ana', 'Bo', 'Cy'], expires_in_s: 7200 },
    },
  );
  assert.deepEqual(invitationRequest({ role: 'trainee', kind: 'class', names: 'ignored' }), {
    batch: false,
    body: { role: 'trainee', kind: 'class' },
  });
  assert.deepEqual(splitNames(' a ,\n b'), ['a', 'b']);
});

test('the form says what is wrong: no name, a name twice, too long, a bad expiry or role', () => {
  const error = (form) => invitationRequest({ role: 'trainee', kind: 'personal', ...form }).error;
  assert.match(error({ names: '  ' }), /give the person’s name/);
  assert.match(error({ names: 'Ana\nAna' }), /“Ana” is given twice/);
  assert.match(error({ names: 'é'.repeat(MAX_NAME_BYTES / 2 + 1) }), new RegExp(`over ${MAX_NAME_BYTES} bytes`));
  assert.equal(error({ names: 'é'.repeat(MAX_NAME_BYTES / 2) }), undefined);
  assert.match(error({ names: 'Ana', expiresHours: '0' }), /above 0/);
  assert.match(error({ names: 'Ana', expiresHours: 'soon' }), /above 0/);
  assert.match(error({ names: 'Ana', role: 'boss' }), /role must be one of trainee, observer, instructor/);
  assert.match(error({ names: 'Ana', kind: 'group' }), /personal or class/);
});

test('the CSV has a header, quotes what needs it and ends its lines with CRLF', () => {
  const csv = linksCsv([
    { name: 'Ana', role: 'trainee', link: 'http://h/#room=r&credentials=t1&name=Ana' },
    { name: 'Bo "B", Jr', role: 'trainee', link: 'http://h/#x' },
    { name: null, role: 'trainee', link: 'http://h/#class=c' },
  ]);
  assert.equal(
    csv,
    'name,role,link\r\nAna,trainee,http://h/#room=r&credentials=t1&name=Ana\r\n"Bo ""B"", Jr",trainee,http://h/#x\r\nclass link,trainee,http://h/#class=c\r\n',
  );
});

test('invitations: active ones revocable, revoked and expired ones not', () => {
  const rows = invitationRows(
    [
      { id: 'a', role: 'trainee', kind: 'personal', name: 'Ana', revoked: false, expires_at: null },
      { id: 'b', role: 'trainee', kind: 'personal', name: 'Bo', revoked: true, expires_at: null },
      { id: 'c', role: 'trainee', kind: 'class', name: null, revoked: false, expires_at: 100 },
    ],
    200,
  );
  assert.deepEqual(
    rows.map((r) => [r.who, r.status, r.revocable]),
    [
      ['Ana', 'active', true],
      ['Bo', 'revoked', false],
      ['class link', 'expired', false],
    ],
  );
});

test("a REST error's line: the server's detail, FastAPI's validation list, else the status", () => {
  assert.equal(
    problemText(403, { detail: { code: 'forbidden', message: "room 'x' is not yours" } }),
    "room 'x' is not yours (forbidden)",
  );
  assert.equal(
    problemText(422, { detail: [{ loc: ['body', 'role'], msg: 'Input should be trainee' }] }),
    'role: Input should be trainee',
  );
  assert.equal(problemText(500, 'Internal Server Error'), 'the server answered HTTP 500');
  assert.equal(problemText(404, { detail: 'Not Found' }), 'Not Found');
});
