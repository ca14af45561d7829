// A replay as the dashboard shows it, from the `replay` event (SPEC §7.12: tick, span, playing,
// speed, checked and mismatched hash ticks, truncated) and the session's assessment: where it
// is, the requests its controls send (SPEC §6.16), the hash status in words (a mismatch is
// said, never hidden), and the timeline's tracks: each trainee's grasps and breaches. No DOM.

/** The speeds offered (the server takes any in [MIN_SPEED, MAX_SPEED]). */
export const SPEEDS = Object.freeze([0.25, 0.5, 1, 2, 4, 8]);
export const MIN_SPEED = 0.25;
export const MAX_SPEED = 8;

/** Where `tick` lies on the replay's span, 0..1. */
export function fractionOf(tick, { start_tick: start, end_tick: end }) {
  if (!(end > start)) return 0;
  return Math.min(Math.max((tick - start) / (end - start), 0), 1);
}

/** The tick at `fraction` (0..1) of the span, a whole tick inside it. */
export function tickAt(fraction, { start_tick: start, end_tick: end }) {
  const f = Math.min(Math.max(Number(fraction) || 0, 0), 1);
  return Math.round(start + f * (end - start));
}

export function seekCommand(tick, replay) {
  const t = Math.round(Number(tick));
  if (!Number.isFinite(t) || t < replay.start_tick || t > replay.end_tick) {
    throw new RangeError(`seek to tick ${tick}: the recording spans ${replay.start_tick}–${replay.end_tick}`);
  }
  return { type: 'replay_seek', tick: t };
}

export function speedCommand(speed) {
  const s = Number(speed);
  if (!(s >= MIN_SPEED && s <= MAX_SPEED)) throw new RangeError(`speed ${speed}: from ${MIN_SPEED} to ${MAX_SPEED}×`);
  return { type: 'replay_speed', speed: s };
}

export const playCommand = (replay) => ({ type: replay?.playing ? 'replay_pause' : 'replay_play' });

/** "12.3 s of 20.0 s": the position in seconds from the session's start. */
export function positionText(replay, physicsHz) {
  const hz = physicsHz > 0 ? physicsHz : 1000;
  const at = (replay.tick - replay.start_tick) / hz;
  const span = (replay.end_tick - replay.start_tick) / hz;
  const state = replay.playing ? `playing at ${replay.speed}×` : 'paused';
  return `${at.toFixed(1)} s of ${span.toFixed(1)} s · ${state}`;
}

/**
 * The recording's hash check in words: {key, text}. `mismatch`: a recorded hash did not match
 * (the re-simulation differs from what was recorded from that tick on: another engine);
 * `ok`: every hash passed so far matched; `unchecked`: none passed yet. A truncated recording
 * says so too.
 */
export function hashStatus(replay, physicsHz = 1000) {
  const seconds = (tick) => ((tick - replay.start_tick) / physicsHz).toFixed(1);
  let status;
  if (replay.mismatch_tick !== null && replay.mismatch_tick !== undefined) {
    status = {
      key: 'mismatch',
      text: `hash mismatch at tick ${replay.mismatch_tick} (${seconds(replay.mismatch_tick)} s): from there this replay is not what was recorded (a different engine version?)`,
    };
  } else if (replay.checked_tick > replay.start_tick) {
    status = {
      key: 'ok',
      text: `recorded hashes match up to tick ${replay.checked_tick} (${seconds(replay.checked_tick)} s)`,
    };
  } else status = { key: 'unchecked', text: 'no recorded hash checked yet' };
  if (replay.truncated) {
    status.text += ' · the recording was cut short (server stopped): it plays to its last whole keyframe';
    status.truncated = true;
  }
  return status;
}

/**
 * The timeline's tracks, one per trainee of the assessment, in ticks: grasps [{from, to,
 * number}], breaches [{tick, level, force_n}] (the assessment's, and any `force_breach` seen
 * since that it lacks), attempts [{from, to, passed}]. Times in the assessment are seconds from
 * the session's start (start_tick).
 */
export function timelineTracks(assessment, seenBreaches = []) {
  const hz = assessment?.physics_hz || 1000;
  const start = assessment?.start_tick ?? 0;
  const tick = (s) => Math.round(start + s * hz);
  const tracks = new Map();
  for (const t of assessment?.trainees ?? []) {
    tracks.set(t.user, {
      user: t.user,
      name: t.name,
      grasps: (t.grasps ?? []).map((g) => ({ number: g.number, from: tick(g.start_s), to: tick(g.end_s) })),
      attempts: (t.attempts ?? []).map((a) => ({
        number: a.number,
        from: tick(a.start_s),
        to: tick(a.end_s),
        passed: a.passed,
      })),
      breaches: [],
    });
  }
  const known = new Set();
  for (const b of [...(assessment?.breaches ?? []), ...seenBreaches]) {
    const key = `${b.user} ${b.tick} ${b.level}`;
    if (known.has(key)) continue;
    known.add(key);
    if (!tracks.has(b.user))
      tracks.set(b.user, { user: b.user, name: `user ${b.user}`, grasps: [], attempts: [], breaches: [] });
    tracks.get(b.user).breaches.push({ tick: b.tick, level: b.level, force_n: b.force_n });
  }
  for (const t of tracks.values()) t.breaches.sort((a, b) => a.tick - b.tick);
  return [...tracks.values()];
}

/** Where the camera looks to follow `user`: the node they hold (its position now), or null. */
export function followPoint(room, tissue, user) {
  const node = room?.users.get(user)?.grab;
  if (node === null || node === undefined || !tissue) return null;
  return tissue.nodePosition(node);
}
