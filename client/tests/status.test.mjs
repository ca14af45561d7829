// ui/status.js: the trainee's status and the words for each way the page can stop (SPEC §9.2).
import assert from 'node:assert/strict';
import { test } from 'node:test';
import { CLOSE_CODES } from '../../protocol/js/wire/index.js';
import { endingOf, LIVE_HELP, liveStatus } from '../src/ui/status.js';

test('live, paused by the instructor, reconnecting and connecting each say so with help', () => {
  assert.deepEqual(liveStatus({ state: 'live' }), { key: 'live', label: 'live', help: LIVE_HELP });
  const paused = liveStatus({ state: 'live', frozen: true });
  assert.equal(paused.key, 'paused');
  assert.match(paused.label, /paused by the instructor/);
  assert.match(liveStatus({ state: 'reconnecting' }).help, /rejoins as you/);
  const restart = liveStatus({ state: 'reconnecting', close: { code: CLOSE_CODES.server_shutdown } });
  assert.match(restart.help, /server is restarting/);
  assert.equal(liveStatus({ state: 'joining' }).key, 'connecting');
  assert.equal(liveStatus({ state: 'connecting', frozen: true }).key, 'connecting');
});

test('a refused link, a closed room, a removal, a full room and an old page each say what to do', () => {
  const bad = endingOf(
    { code: CLOSE_CODES.unauthorised, reason: 'unauthorised' },
    { code: 'unauthorised', message: 'wrong credentials for this room and role' },
  );
  assert.equal(bad.key, 'bad_link');
  assert.match(bad.text, /does not exist, or the link is wrong or was revoked/);
  assert.match(bad.todo, /new one/);
  // A closed room that is still listed refuses the join with unauthorised and says it is closed.
  assert.equal(
    endingOf({ code: CLOSE_CODES.unauthorised }, { code: 'unauthorised', message: 'the room is closed' }).key,
    'room_closed',
  );
  assert.equal(endingOf({ code: CLOSE_CODES.room_closed, reason: 'room closed' }).key, 'room_closed');
  const removed = endingOf({ code: CLOSE_CODES.removed, reason: 'removed by the instructor' });
  assert.equal(removed.key, 'removed');
  assert.equal(removed.text, 'No reason was given.');
  assert.match(endingOf({ code: CLOSE_CODES.removed, reason: 'please rejoin as Ana' }).text, /“please rejoin as Ana”/);
  assert.match(endingOf({ code: CLOSE_CODES.room_full }).title, /full/);
  const old = endingOf(
    { code: CLOSE_CODES.unsupported_version },
    { code: 'unsupported_version', supported_versions: [3] },
  );
  assert.match(old.text, /version 3/);
  assert.match(old.todo, /Reload/);
  assert.equal(endingOf({ code: CLOSE_CODES.replaced }).key, 'replaced');
  assert.match(endingOf({ code: 1006, reason: '' }).text, /1006/);
});
