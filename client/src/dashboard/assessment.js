// The instructor's assessment form checked before it is sent: the room's force limits
// (warning and damage, N, each in (0, max_force_n], warning at most damage) and its task (a
// name of rooms.exercises, "" for none), as the `set_assessment` request (SPEC §6.15). A
// value out of range gets a message naming it instead of an encoder's exception.
import { LIMITS } from '../../../protocol/js/wire/codes.js';

/** A task's name on the wire (codes.json `settings.task` pattern). */
export const TASK_PATTERN = /^[a-z_]{0,32}$/;
/** The tasks the server ships (docs/exercises.md): offered in the form, others may be typed. */
export const KNOWN_TASKS = Object.freeze(['retraction', 'stretch_and_hold', 'bimanual_lift']);

function newtonsProblem(raw, label, max) {
  const text = String(raw ?? '').trim();
  const value = Number(text);
  if (text === '' || !Number.isFinite(value)) return `${label}: enter a force in N`;
  if (value <= 0) return `${label} must be more than 0 N`;
  if (value > max) return `${label} must be at most ${max} N`;
  return null;
}

/**
 * The set_assessment command from the form's values {warning, damage, task} (text), or the
 * problems: {command, problems} with problems a {field: message} object (empty: send it).
 */
export function checkAssessment(values, maxForceN = LIMITS.max_force_n) {
  const problems = {};
  const warning = newtonsProblem(values.warning, 'warning', maxForceN);
  const damage = newtonsProblem(values.damage, 'damage', maxForceN);
  if (warning) problems.warning = warning;
  if (damage) problems.damage = damage;
  if (!warning && !damage && Number(values.warning) > Number(values.damage)) {
    problems.warning = 'the warning limit must be at most the damage limit';
  }
  const task = String(values.task ?? '').trim();
  if (!TASK_PATTERN.test(task)) problems.task = 'task: lower-case letters and _ only, at most 32 (empty: no task)';
  if (Object.keys(problems).length) return { command: null, problems };
  const command = {
    type: 'set_assessment',
    force_limits: { warning_n: Number(values.warning), damage_n: Number(values.damage) },
    task,
  };
  return { command, problems };
}

/** The form's values for the room's settings (SPEC §7.1 `force_limits`, `task`). */
export function assessmentValues(settings) {
  const limits = settings?.force_limits;
  return {
    warning: limits ? String(limits.warning_n) : '',
    damage: limits ? String(limits.damage_n) : '',
    task: settings?.task ?? '',
  };
}
