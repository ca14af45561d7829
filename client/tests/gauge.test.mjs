// ui/gauge.js: the force gauge's level and position on its bar.
import assert from 'node:assert/strict';
import { test } from 'node:test';
import {
  breachText,
  FORCE_DAMAGE_N,
  FORCE_WARNING_N,
  GAUGE_HEADROOM,
  gaugeFraction,
  gaugeLevel,
  gaugeText,
  limitsOf,
} from '../src/ui/gauge.js';

test('below the warning mark is ok, from it a warning, from the damage mark over', () => {
  assert.equal(gaugeLevel(null), 'none');
  assert.equal(gaugeLevel(0), 'ok');
  assert.equal(gaugeLevel(FORCE_WARNING_N - 0.01), 'ok');
  assert.equal(gaugeLevel(FORCE_WARNING_N), 'warning');
  assert.equal(gaugeLevel(FORCE_DAMAGE_N), 'over');
  assert.equal(gaugeLevel(NaN), 'none');
  // The room's own limits replace the defaults.
  assert.equal(gaugeLevel(3, { warningN: 0.5, damageN: 1 }), 'over');
  assert.equal(gaugeLevel(3, { warningN: 4, damageN: 8 }), 'ok');
});

test('the bar fills in proportion up to the headroom past the damage mark', () => {
  assert.equal(gaugeFraction(null), 0);
  assert.equal(gaugeFraction(FORCE_DAMAGE_N), 1 / GAUGE_HEADROOM);
  assert.equal(gaugeFraction(1000), 1);
  assert.equal(gaugeFraction(1, { damageN: 1 / GAUGE_HEADROOM }), 1);
});

test("the room's force limits come from its settings, the defaults without them", () => {
  assert.deepEqual(limitsOf({ force_limits: { warning_n: 10, damage_n: 13.5 } }), { warningN: 10, damageN: 13.5 });
  assert.deepEqual(limitsOf({}), { warningN: FORCE_WARNING_N, damageN: FORCE_DAMAGE_N });
  assert.deepEqual(limitsOf(null), { warningN: FORCE_WARNING_N, damageN: FORCE_DAMAGE_N });
  // Equal limits are allowed (warning_n <= damage_n): the warning band is empty.
  assert.equal(gaugeLevel(3, { warningN: 3, damageN: 3 }), 'over');
});

test('over the limit says so with the limit; a breach of mine in words', () => {
  const limits = { warningN: 2, damageN: 5 };
  assert.equal(gaugeText('over', limits), 'over the limit of 5 N: ease off');
  assert.equal(gaugeText('warning', limits), 'firm: past the warning mark of 2 N');
  assert.equal(gaugeText('ok', limits), '');
  assert.equal(
    breachText({ level: 'damage', force_n: 6.04 }, limits),
    'too hard: past the damage limit of 5 N (6.04 N)',
  );
  assert.match(
    breachText({ level: 'warning', force_n: 2.5 }, limits),
    /^careful: past the warning limit of 2 N \(2\.50 N\)$/,
  );
});
