// ui/gauge.js: the force gauge's level and position on its bar.
import assert from 'node:assert/strict';
import { test } from 'node:test';
import { FORCE_DAMAGE_N, FORCE_WARNING_N, GAUGE_HEADROOM, gaugeFraction, gaugeLevel } from '../src/ui/gauge.js';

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
