// Each trainee's reaction force over time, as the instructor's force–time charts draw it: fed
// the live `forces`/`force` messages (SPEC §7.9, timed by their tick) and the grabs' ends, or
// loaded whole from a finished session's assessment (its per-trainee `force_series`), with the
// room's warning and damage limits as two level lines (a loaded session's as they changed over
// it: `limit_changes`). No DOM.

/** Seconds of live force kept per trainee (the chart's width). */
export const FORCE_WINDOW_S = 60;
/** Points kept per trainee whatever the window (at 30 sends a second: 100 s). */
export const MAX_POINTS = 3000;

const magnitude = (v) => Math.hypot(v[0], v[1], v[2]);

export class ForceSeries {
  constructor({ windowS = FORCE_WINDOW_S, maxPoints = MAX_POINTS } = {}) {
    this.windowS = windowS;
    this.maxPoints = maxPoints;
    this.series = new Map(); // user → {t: number[], f: number[]}
    this.names = new Map(); // user → name (a loaded session's trainees)
    this.whole = false; // loaded from a session: live messages no longer change it
    this.limitChanges = []; // a loaded session's [{t, warningN, damageN}], oldest first
    this.lastTick = null;
    this.lastTimeS = null; // the newest time pushed: where an idle trainee's flat line ends
  }

  clear() {
    this.series.clear();
    this.names.clear();
    this.whole = false;
    this.limitChanges = [];
    this.lastTick = null;
    this.lastTimeS = null;
  }

  /** A decoded server message; `physicsHz` turns its tick into seconds. */
  handle(m, physicsHz) {
    if (m.type === 'replay') return this._moved(m.tick);
    if (this.whole || !(physicsHz > 0)) return;
    if (m.type === 'forces') {
      this._moved(m.tick);
      for (const { user, force_n } of m.forces) this.push(user, m.tick / physicsHz, magnitude(force_n));
    } else if (m.type === 'force') {
      this._moved(m.tick);
      this.push(m.user, m.tick / physicsHz, magnitude(m.force_n));
    } else if (m.type === 'grab_granted' || m.type === 'grab_ended') {
      this._moved(m.tick);
      this.push(m.user, m.tick / physicsHz, 0); // the line starts from and falls back to zero
    }
  }

  /** A tick earlier than the last one seen (a replay's seek back, a restore) starts afresh. */
  _moved(tick) {
    if (this.lastTick !== null && tick < this.lastTick && !this.whole) {
      this.series.clear();
      this.lastTimeS = null;
    }
    this.lastTick = tick;
  }

  push(user, timeS, newtons) {
    if (!this.series.has(user)) this.series.set(user, { t: [], f: [] });
    const s = this.series.get(user);
    if (s.t.length && timeS < s.t.at(-1)) return; // out of order: a force sent before a release
    s.t.push(timeS);
    s.f.push(newtons);
    this.lastTimeS = Math.max(this.lastTimeS ?? timeS, timeS);
    let drop = 0;
    while (drop < s.t.length && s.t[drop] < timeS - this.windowS) drop++;
    drop = Math.max(drop, s.t.length - this.maxPoints);
    if (drop > 0) {
      s.t.splice(0, drop);
      s.f.splice(0, drop);
    }
  }

  /**
   * A finished session's curves, whole, from its assessment (`trainees[].force_series`, times
   * from the session's start): placed on the room's clock (start_tick / physics_hz + t_s) so a
   * replay's position falls on them.
   */
  load(assessment) {
    this.clear();
    const offset = (assessment.start_tick ?? 0) / (assessment.physics_hz || 1);
    for (const trainee of assessment.trainees ?? []) {
      const { t_s: t = [], force_n: f = [] } = trainee.force_series ?? {};
      if (t.length !== f.length) throw new RangeError(`user ${trainee.user}: ${t.length} times, ${f.length} forces`);
      this.series.set(trainee.user, { t: t.map((x) => x + offset), f: f.slice() });
      this.names.set(trainee.user, trainee.name);
    }
    this.limitChanges = (assessment.limit_changes ?? []).map((c) => ({
      t: c.time_s + offset,
      warningN: c.warning_n,
      damageN: c.damage_n,
    }));
    this.whole = true;
  }

  users() {
    return [...this.series.keys()];
  }

  of(user) {
    return this.series.get(user) ?? { t: [], f: [] };
  }

  /** Forget users no longer in the room (a loaded session keeps its trainees). */
  keep(users) {
    if (this.whole) return;
    for (const user of this.series.keys()) if (!users.has(user)) this.series.delete(user);
  }

  /**
   * uPlot's data for `user`: time, force, and the warning and damage levels at every time. A
   * trainee with no force yet gets a line at zero over the last window, so the limits show. A
   * loaded session's levels are those in force at each time; `limits` where it has none.
   */
  chartData(user, limits) {
    let { t, f } = this.of(user);
    if (t.length === 0 && this.lastTimeS !== null) {
      t = [Math.max(this.lastTimeS - this.windowS, 0), this.lastTimeS];
      f = [0, 0];
    }
    const at = t.map((time) => this.limitsAt(time, limits));
    return [t.slice(), f.slice(), at.map((l) => l.warningN), at.map((l) => l.damageN)];
  }

  /** The limits in force at `timeS` in a loaded session (the last change at or before it), else `limits`. */
  limitsAt(timeS, limits) {
    let now = limits;
    for (const change of this.limitChanges) {
      if (change.t > timeS) break;
      now = change;
    }
    return { warningN: now.warningN, damageN: now.damageN };
  }

  /** The largest force of `user` in what is kept, N (0 with none). */
  peak(user) {
    return Math.max(0, ...this.of(user).f);
  }
}
