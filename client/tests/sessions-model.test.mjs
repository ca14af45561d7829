// dashboard/sessions-model.js: a room's sessions as rows, report downloads, the replay's join.
import assert from 'node:assert/strict';
import { test } from 'node:test';
import {
  dispositionName,
  formatDuration,
  replayJoin,
  sessionRow,
  sessionRows,
} from '../src/dashboard/sessions-model.js';

test('durations read short', () => {
  assert.equal(formatDuration(42.4), '42 s');
  assert.equal(formatDuration(185), '3 min 05 s');
  assert.equal(formatDuration(3720), '1 h 02 min');
  assert.equal(formatDuration(null), '–');
});

test('a session is complete, truncated or still recording; its reports are under its id', () => {
  const row = sessionRow({
    session: 's-abc',
    started_at: '2026-12-17T10:00:00Z',
    ended_at: '2026-12-17T10:01:00Z',
    duration_s: 60,
    complete: true,
    truncated: false,
    trainees: [{ user: 2, name: 'Ana' }, 'Bo'],
  });
  assert.equal(row.id, 's-abc');
  assert.equal(row.state, 'complete');
  assert.equal(row.duration, '1 min 00 s');
  assert.deepEqual(row.trainees, ['Ana', 'Bo']);
  assert.match(row.when, /^2026-12-17 \d\d:\d\d$/);
  assert.deepEqual(
    row.reports.map((r) => [r.path, r.filename]),
    [
      ['/api/sessions/s-abc/report', 's-abc.html'],
      ['/api/sessions/s-abc/report.csv', 's-abc.csv'],
      ['/api/sessions/s-abc/report.json', 's-abc.json'],
      ['/api/sessions/s-abc/xapi.json', 's-abc.xapi.json'],
    ],
  );
  const [live, cut] = sessionRows([
    { id: 's-live', ended_at: null, complete: false, live: true, truncated: false },
    { id: 's-cut', ended_at: null, complete: false, truncated: true },
  ]);
  assert.equal(live.state, 'recording');
  assert.equal(cut.state, 'truncated');
  assert.match(cut.stateText, /server stopped/);
  assert.equal(sessionRow({ id: 's-x', started_at: 0 }).when.length, 16);
});

test("a download's file name comes from Content-Disposition", () => {
  assert.equal(dispositionName('attachment; filename="s-1-report.html"', 'x'), 's-1-report.html');
  assert.equal(dispositionName("attachment; filename*=UTF-8''s%20a.csv", 'x'), 's a.csv');
  assert.equal(dispositionName(null, 'fallback.json'), 'fallback.json');
});

test("the replay's answer is joined as an instructor, or says what it lacks", () => {
  assert.deepEqual(replayJoin({ room: 'replay-s-abc', credentials: 'p' }), {
    room: 'replay-s-abc',
    credentials: 'p',
    role: 'instructor',
  });
  assert.equal(replayJoin({ room: 'r', token: 't' }).credentials, 't');
  assert.throws(() => replayJoin({ credentials: 'p' }), /names no room/);
  assert.throws(() => replayJoin({ room: 'r' }), /no credential/);
});
