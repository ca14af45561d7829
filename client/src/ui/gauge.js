// The force gauge: the magnitude of my grab's reaction force (SPEC §7.9 `force`) on a bar with
// a warning mark and a damage mark at the room's force limits (`settings.force_limits`, SPEC
// §7.1; an instructor changes them with `set_assessment`), and a clear warning when over.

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
/**
 * The room's limits from its settings (SPEC §7.1 `force_limits`) as the gauge takes them;
 * the defaults for a server that sends none.
 */
export function limitsOf(settings) {
  const limits = settings?.force_limits;
  if (!limits) return { warningN: FORCE_WARNING_N, damageN: FORCE_DAMAGE_N };
  return { warningN: limits.warning_n, damageN: limits.damage_n };
}

/** What the gauge says at a level, in words (a warning a trainee cannot miss when over). */
export function gaugeText(level, { warningN = FORCE_WARNING_N, damageN = FORCE_DAMAGE_N } = {}) {
  if (level === 'over') return `over the limit of ${damageN} N: ease off`;
  if (level === 'warning') return `firm: past the warning mark of ${warningN} N`;
  return '';
}

/** A `force_breach` (SPEC §7.11) of mine, in words: which limit, how hard. */
export function breachText({ level, force_n: newtons }, limits = {}) {
  const { warningN = FORCE_WARNING_N, damageN = FORCE_DAMAGE_N } = limits;
  return level === 'damage'
    ? `too hard: past the damage limit of ${damageN} N (${newtons.toFixed(2)} N)`
    : `careful: past the warning limit of ${warningN} N (${newtons.toFixed(2)} N)`;
}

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

  /** The warning and damage marks, N (the room's limits: limitsOf(settings)). */
  setLimits({ warningN = FORCE_WARNING_N, damageN = FORCE_DAMAGE_N } = {}) {
    if (!(warningN > 0 && damageN >= warningN)) throw new RangeError('need 0 < warningN <= damageN');
    if (this.limits?.warningN === warningN && this.limits?.damageN === damageN) return;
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
    this.parts.state.textContent = gaugeText(level, this.limits);
    this.bar.setAttribute('aria-valuenow', level === 'none' ? '0' : newtons.toFixed(2));
  }
}
