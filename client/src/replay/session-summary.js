// A session's assessment (server: rooms.assessment, docs/assessment.md) summed up for the replay
// view: per trainee the metrics that matter (peak and mean force, impulse, time over the
// limits, breaches, grasps) and the task's attempts in order, with the learning curve's points
// (each attempt's peak force against the damage limit, passed or not). No DOM.

const fixed = (v, digits) => (v === null || v === undefined || !Number.isFinite(v) ? '–' : v.toFixed(digits));

/** The summary table's columns: key in `metrics`, heading, digits. */
export const SUMMARY_COLUMNS = Object.freeze([
  ['peak_force_n', 'peak N', 2],
  ['mean_force_n', 'mean N', 2],
  ['impulse_n_s', 'N·s', 2],
  ['time_over_warning_s', 's over warning', 1],
  ['time_over_damage_s', 's over damage', 1],
  ['breaches', 'breaches', 0],
  ['grasps', 'grasps', 0],
]);

/** An attempt's criteria in words: "target_displacement_mm 12.0 ≥ 10 ✓ · time_s – ≤ 30 ✗". */
export function criteriaText(criteria = []) {
  return criteria
    .map((c) => {
      const upper = /force|time_s/.test(c.name);
      return `${c.name} ${fixed(c.value, 1)} ${upper ? '≤' : '≥'} ${c.limit} ${c.passed ? '✓' : '✗'}`;
    })
    .join(' · ');
}

/**
 * One row per trainee: {user, name, cells: [text per SUMMARY_COLUMNS], attempts: [{number,
 * task, passed, open, text}], passed, tried, curve: [{number, peakN, passed}], damageN}.
 */
export function traineeSummaries(assessment) {
  const damageN = assessment?.limits?.damage_n ?? null;
  return (assessment?.trainees ?? []).map((t) => {
    const metrics = t.metrics ?? {};
    const attempts = (t.attempts ?? []).map((a) => ({
      number: a.number,
      task: a.task,
      passed: Boolean(a.passed),
      open: Boolean(a.open),
      text: criteriaText(a.criteria),
    }));
    const curve = (t.attempts ?? []).map((a) => ({
      number: a.number,
      peakN: a.criteria?.find((c) => c.name === 'peak_force_n')?.value ?? null,
      passed: Boolean(a.passed),
    }));
    return {
      user: t.user,
      name: t.name,
      cells: SUMMARY_COLUMNS.map(([key, , digits]) => fixed(metrics[key], digits)),
      attempts,
      passed: attempts.filter((a) => a.passed).length,
      tried: attempts.length,
      curve,
      damageN,
    };
  });
}

/**
 * The learning curve as SVG coordinates in a width × height box: x by attempt number, y by
 * peak force (the scale tops at 1.4 × the damage limit or the largest peak), the damage line's y.
 */
export function curvePoints(curve, damageN, { width = 160, height = 40 } = {}) {
  const known = curve.filter((p) => p.peakN !== null);
  const top = Math.max((damageN ?? 0) * 1.4, ...known.map((p) => p.peakN), 1e-9);
  const n = Math.max(curve.length - 1, 1);
  const y = (v) => +(height - (height * Math.min(v, top)) / top).toFixed(1);
  return {
    points: known.map((p) => ({ x: +((width * (p.number - 1)) / n).toFixed(1), y: y(p.peakN), passed: p.passed })),
    damageY: damageN === null ? null : y(damageN),
  };
}
