// The force gauge: the magnitude of my grab's reaction force (SPEC §7.9 `force`) on a bar with
// a warning mark and a damage mark. The room's limits are to come from the assessment (issue
// 19); until then these defaults, and `limits` may be given.

/** Default warning mark, N: a pull this hard is firm handling of soft tissue. */
export const FORCE_WARNING_N = 2;
/** Default damage mark, N: past it the pull would tear or bruise; the gauge shows "over". */
export const FORCE_DAMAGE_N = 5;
/** The bar's full scale is this many times the damage mark (room to show how far over). */
export const GAUGE_HEADROOM = 1.4;

/** 'none' (no grab), 'ok', 'warning' or 'over' for a force of `newtons` (null: no grab). */
export function gaugeLevel(newtons, { warningN = FORCE_WARNING_N, damageN = FORCE_DAMAGE_N } = {}) {
  if (newtons === null || newtons === undefined || !Number.isFinite(newtons)) return 'none';
  if (newtons >= damageN) return 'over';
  if (newtons >= warningN) return 'warning';
  return 'ok';
}

/** Where `newtons` lies on the bar, 0..1. */
export function gaugeFraction(newtons, { damageN = FORCE_DAMAGE_N } = {}) {
  if (!(newtons > 0)) return 0;
  return Math.min(newtons / (damageN * GAUGE_HEADROOM), 1);
}

export class ForceGauge {
  /**
   * @param {HTMLElement} element filled with the bar, its marks and the figure
   * @param {{warningN?: number, damageN?: number}} limits
   */
  constructor(element, limits = {}) {
    this.element = element;
    element.classList.add('gauge');
    element.innerHTML = `
      <div class="gauge-head"><span>force</span> <b data-g="value">–</b> N <span class="gauge-state" data-g="state"></span></div>
      <div class="gauge-bar" role="meter" aria-label="reaction force" aria-valuemin="0">
        <div class="gauge-fill" data-g="fill"></div>
        <div class="gauge-mark warning" data-g="warning"></div>
        <div class="gauge-mark damage" data-g="damage"></div>
      </div>`;
    this.parts = Object.fromEntries([...element.querySelectorAll('[data-g]')].map((e) => [e.dataset.g, e]));
    this.bar = element.querySelector('.gauge-bar');
    this.newtons = null;
    this.setLimits(limits);
  }

  /** The warning and damage marks, N (the room's limits when the assessment gives them). */
  setLimits({ warningN = FORCE_WARNING_N, damageN = FORCE_DAMAGE_N } = {}) {
    if (!(warningN > 0 && damageN > warningN)) throw new RangeError('need 0 < warningN < damageN');
    this.limits = { warningN, damageN };
    const full = damageN * GAUGE_HEADROOM;
    this.parts.warning.style.left = `${(100 * warningN) / full}%`;
    this.parts.damage.style.left = `${(100 * damageN) / full}%`;
    this.parts.warning.title = `warning ${warningN} N`;
    this.parts.damage.title = `damage ${damageN} N`;
    this.bar.setAttribute('aria-valuemax', String(full));
    this.show(this.newtons);
  }

  /** Show a force magnitude, N, or null when I hold nothing. */
  show(newtons) {
    this.newtons = newtons;
    const level = gaugeLevel(newtons, this.limits);
    this.element.dataset.level = level;
    this.parts.value.textContent = level === 'none' ? '–' : newtons.toFixed(2);
    this.parts.fill.style.width = `${100 * gaugeFraction(newtons, this.limits)}%`;
    this.parts.state.textContent = level === 'over' ? 'over the limit' : level === 'warning' ? 'firm' : '';
    this.bar.setAttribute('aria-valuenow', level === 'none' ? '0' : newtons.toFixed(2));
  }
}
