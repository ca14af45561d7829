// What penetration depth a room can afford, from its measured tick times (SPEC §7.10 `stats`:
// tick_ms, active_nodes). A deeper region simulates more nodes; the estimate takes a tick's
// time as proportional to the nodes it simulates and those as growing with the depth cubed,
// up to the whole organ (docs/tissue-presets.md, "Depth"), from the busiest tick seen lately.

/** Share of the tick period (1 / physics_hz) a tick may take and still keep up. */
export const TICK_BUDGET_SHARE = 0.8;
/** Stats messages (about one a second) the busiest tick is taken from. */
export const BUDGET_WINDOW = 60;

export class DepthBudget {
  constructor() {
    this.samples = []; // {tickMs, activeNodes, depth}
  }

  clear() {
    this.samples.length = 0;
  }

  /** One stats message, with the settings in force when it was measured. */
  push(stats, settings) {
    if (!settings) return;
    this.samples.push({ tickMs: stats.tick_ms, activeNodes: stats.active_nodes, depth: settings.depth });
    if (this.samples.length > BUDGET_WINDOW) this.samples.shift();
  }

  /** The busiest tick measured under a grab (the most active nodes), or null. */
  busiest() {
    let best = null;
    for (const s of this.samples) if (s.activeNodes > 0 && (!best || s.activeNodes > best.activeNodes)) best = s;
    return best;
  }

  /** The tick time, ms, that `depth` would take on an organ of `nodeTotal` nodes; null if unmeasured. */
  predictTickMs(depth, nodeTotal) {
    const b = this.busiest();
    if (!b) return null;
    const nodes = Math.min(nodeTotal, b.activeNodes * (depth / b.depth) ** 3);
    return (b.tickMs * nodes) / b.activeNodes;
  }

  /**
   * {allowed, predictedMs, budgetMs, measured} for `depth`: allowed the deepest depth up to
   * `depth` whose predicted tick fits TICK_BUDGET_SHARE of the period (at least 1).
   */
  check(depth, { nodeTotal, physicsHz }) {
    const budgetMs = (TICK_BUDGET_SHARE * 1000) / physicsHz;
    const predictedMs = this.predictTickMs(depth, nodeTotal);
    if (predictedMs === null) return { allowed: depth, predictedMs, budgetMs, measured: false };
    let allowed = depth;
    while (allowed > 1 && this.predictTickMs(allowed, nodeTotal) > budgetMs) allowed--;
    return { allowed, predictedMs, budgetMs, measured: true };
  }
}
