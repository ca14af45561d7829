// dashboard/assessment.js: the limits and task form checked into set_assessment.
import assert from 'node:assert/strict';
import { test } from 'node:test';
import { assessmentValues, checkAssessment } from '../src/dashboard/assessment.js';

test('valid limits and a task make the request', () => {
  const { command, problems } = checkAssessment({ warning: '2.5', damage: ' 10 ', task: 'retraction' });
  assert.deepEqual(problems, {});
  assert.deepEqual(command, {
    type: 'set_assessment',
    force_limits: { warning_n: 2.5, damage_n: 10 },
    task: 'retraction',
  });
  assert.equal(checkAssessment({ warning: '3', damage: '3', task: '' }).command.task, '');
});

test('each bad value names its field and bound', () => {
  const bad = checkAssessment({ warning: '', damage: '0', task: 'Retract!' }, 1000);
  assert.equal(bad.command, null);
  assert.deepEqual(Object.keys(bad.problems).sort(), ['damage', 'task', 'warning']);
  assert.match(bad.problems.warning, /enter a force/);
  assert.match(bad.problems.damage, /more than 0 N/);
  assert.match(bad.problems.task, /lower-case/);
  assert.match(checkAssessment({ warning: '1', damage: '2000', task: '' }, 1000).problems.damage, /at most 1000 N/);
  assert.match(checkAssessment({ warning: '6', damage: '5', task: '' }).problems.warning, /at most the damage/);
  assert.match(checkAssessment({ warning: '1', damage: '5', task: 'a'.repeat(33) }).problems.task, /at most 32/);
});

test("the form shows the room's settings", () => {
  assert.deepEqual(assessmentValues({ force_limits: { warning_n: 2, damage_n: 5 }, task: 'bimanual_lift' }), {
    warning: '2',
    damage: '5',
    task: 'bimanual_lift',
  });
  assert.deepEqual(assessmentValues({}), { warning: '', damage: '', task: '' });
});
