// replay/session-summary.js: a session's assessment per trainee, attempts and learning curve.
import assert from 'node:assert/strict';
import { test } from 'node:test';
import { criteriaText, curvePoints, SUMMARY_COLUMNS, traineeSummaries } from '../src/replay/session-summary.js';

const ASSESSMENT = {
  limits: { warning_n: 2, damage_n: 5 },
  trainees: [
    {
      user: 2,
      name: 'Ana',
      metrics: {
        peak_force_n: 6.125,
        mean_force_n: 1.5,
        impulse_n_s: 3,
        time_over_warning_s: 1.25,
        breaches: 2,
        grasps: 1,
      },
      attempts: [
        {
          number: 1,
          task: 'retraction',
          passed: false,
          open: false,
          criteria: [
            { name: 'target_displacement_mm', value: 12, limit: 10, passed: true },
            { name: 'time_s', value: null, limit: 30, passed: false },
            { name: 'peak_force_n', value: 6.125, limit: 5, passed: false },
          ],
        },
        {
          number: 2,
          task: 'retraction',
          passed: true,
          criteria: [{ name: 'peak_force_n', value: 3, limit: 5, passed: true }],
        },
      ],
    },
  ],
};

test("each trainee's metrics in the table's columns, attempts counted", () => {
  const [ana] = traineeSummaries(ASSESSMENT);
  assert.equal(ana.cells.length, SUMMARY_COLUMNS.length);
  assert.deepEqual(ana.cells, ['6.13', '1.50', '3.00', '1.3', '–', '2', '1']);
  assert.deepEqual([ana.passed, ana.tried, ana.damageN], [1, 2, 5]);
  assert.deepEqual(ana.curve, [
    { number: 1, peakN: 6.125, passed: false },
    { number: 2, peakN: 3, passed: true },
  ]);
  assert.equal(ana.attempts[0].text, 'target_displacement_mm 12.0 ≥ 10 ✓ · time_s – ≤ 30 ✗ · peak_force_n 6.1 ≤ 5 ✗');
  assert.deepEqual(traineeSummaries(null), []);
  assert.equal(criteriaText(), '');
});

test('the learning curve spans its box, the damage line at its level', () => {
  const [ana] = traineeSummaries(ASSESSMENT);
  const { points, damageY } = curvePoints(ana.curve, 5, { width: 100, height: 70 });
  assert.deepEqual(points, [
    { x: 0, y: 8.8, passed: false },
    { x: 100, y: 40, passed: true },
  ]);
  assert.equal(damageY, 20);
  assert.deepEqual(curvePoints([], null).points, []);
});
