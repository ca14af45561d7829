// What the trainee page says about the connection: one status (live, paused by the instructor,
// reconnecting, …) with one line of help, and, when the page cannot go on, what happened and
// what to do, from the close code and the error the server sent before it (SPEC §9.2, §6.1).
// Plain data: the HUD and the ending panel show it.
import { CLOSE_CODES, LIMITS } from '../../../protocol/js/wire/index.js';

export const LIVE_HELP =
  'Press on the organ to grab it, drag to pull, release to let go. Drag elsewhere to turn the view.';

/**
 * The status while the page can go on: {key, label, help}.
 * @param {{state: string, frozen?: boolean, close?: {code: number}|null}} at
 *   state: the connection's (net/connection.js STATES); frozen: the room's settings.frozen.
 */
export function liveStatus({ state, frozen = false, close = null }) {
  if (state === 'live' && frozen)
    return {
      key: 'paused',
      label: 'paused by the instructor',
      help: 'The organ is held still; grabs wait until the instructor resumes.',
    };
  if (state === 'live') return { key: 'live', label: 'live', help: LIVE_HELP };
  if (state === 'reconnecting') {
    const restarting = close?.code === CLOSE_CODES.server_shutdown;
    return {
      key: 'reconnecting',
      label: 'reconnecting…',
      help: restarting
        ? 'The server is restarting; the page rejoins as you when it is back.'
        : 'The connection dropped; the page rejoins as you by itself.',
    };
  }
  if (state === 'closed') return { key: 'ended', label: 'disconnected', help: '' };
  return { key: 'connecting', label: 'connecting…', help: 'Joining the room.' };
}

/**
 * Why the page stopped, for a final close (SPEC §9.2): {key, title, text, todo}.
 * @param {{code: number, reason?: string}} close the WebSocket close
 * @param {{code: string, message?: string, supported_versions?: number[]}|null} error the
 *   server's last `error` before the close (a refused join says why in it, SPEC §6.1)
 */
export function endingOf(close, error = null) {
  const code = close?.code;
  const reason = close?.reason ?? '';
  switch (code) {
    case CLOSE_CODES.unauthorised:
      if (/closed/.test(error?.message ?? '')) return roomClosed();
      return {
        key: 'bad_link',
        title: 'This link was not accepted',
        text: 'The room does not exist, or the link is wrong or was revoked.',
        todo: 'Check the link, or ask your instructor for a new one.',
      };
    case CLOSE_CODES.room_closed:
      return roomClosed();
    case CLOSE_CODES.removed:
      return {
        key: 'removed',
        title: 'The instructor removed you from the room',
        text: DEFAULT_REMOVE_REASON.test(reason) ? 'No reason was given.' : `Their reason: “${reason}”.`,
        todo: 'Ask the instructor before you join again.',
      };
    case CLOSE_CODES.room_full:
      return {
        key: 'full',
        title: 'The room is full',
        text: `It already has as many people as it takes (at most ${LIMITS.max_users}).`,
        todo: 'Try again when someone has left, or ask for another room.',
      };
    case CLOSE_CODES.unsupported_version: {
      const versions = error?.supported_versions?.join(', ');
      return {
        key: 'version',
        title: 'This page is out of date',
        text: `The server speaks protocol ${versions ? `version ${versions}` : 'another version'}.`,
        todo: 'Reload the page to get the current one.',
      };
    }
    case CLOSE_CODES.replaced:
      return {
        key: 'replaced',
        title: 'You joined from another tab or device',
        text: 'That one took over; this page stopped so the two do not take turns.',
        todo: 'Go on in the other one, or join again here.',
      };
    case 1000:
      return { key: 'left', title: 'You left the room', text: '', todo: 'Join again from the form.' };
    default:
      return {
        key: 'other',
        title: 'Disconnected',
        text: `The connection closed (${code}${reason ? `: ${reason}` : ''}).`,
        todo: 'Join again from the form.',
      };
  }
}

/** The close reasons a remove_user without a reason gets (server/rooms/handlers.py). */
const DEFAULT_REMOVE_REASON = /^(removed( by the instructor)?)?$/;

function roomClosed() {
  return {
    key: 'room_closed',
    title: 'The room was closed',
    text: 'The instructor (or the server) closed it.',
    todo: 'Join another room from the form.',
  };
}
