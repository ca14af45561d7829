// The instructor's force–time charts: one uPlot per trainee (force-series.js holds the data)
// with the room's warning and damage limits drawn as dashed level lines, and in a replay a
// vertical line at the replay's position. The followed trainee's chart is marked.
import uPlot from 'uplot';
import 'uplot/dist/uPlot.min.css';
import { userColour } from '../state/room-state.js';
import { si } from './charts.js';
import { GAUGE_HEADROOM } from '../ui/gauge.js';

const WIDTH = 360;
const HEIGHT = 170;

function cursorHook(charts) {
  return (u) => {
    if (charts.cursorS === null || u.scales.x.min === null) return;
    const at = Math.min(Math.max(charts.cursorS, u.scales.x.min), u.scales.x.max); // the end's last tick too
    const x = u.valToPos(at, 'x', true);
    const { ctx, bbox } = u;
    ctx.save();
    ctx.strokeStyle = '#7cf';
    ctx.lineWidth = 2;
    ctx.beginPath();
    ctx.moveTo(x, bbox.top);
    ctx.lineTo(x, bbox.top + bbox.height);
    ctx.stroke();
    ctx.restore();
  };
}

export class ForceCharts {
  constructor(element) {
    this.element = element;
    this.charts = new Map(); // user → {box, plot, key}
    this.cursorS = null;
    this.limits = null;
    this.empty = document.createElement('p');
    this.empty.className = 'hint';
    this.empty.textContent = 'no trainee yet';
    element.appendChild(this.empty);
  }

  _chart(user, name) {
    const top = () => this.limits.damageN * GAUGE_HEADROOM; // the limits always in view
    const box = document.createElement('div');
    box.className = 'chart force-chart';
    box.dataset.user = String(user);
    this.element.appendChild(box);
    const colour = userColour(user).css;
    const plot = new uPlot(
      {
        width: WIDTH,
        height: HEIGHT,
        title: `${name}: force (N)`,
        scales: { x: { time: false }, y: { range: (_u, _lo, hi) => [0, Math.max(hi, top())] } },
        axes: [
          { stroke: '#aab', grid: { stroke: '#333a48' }, values: (_u, ticks) => ticks.map((t) => `${si(t)} s`) },
          { stroke: '#aab', grid: { stroke: '#333a48' }, size: 44, values: (_u, ticks) => ticks.map(si) },
        ],
        series: [
          {},
          { label: 'force', stroke: colour, width: 1.5 },
          { label: 'warning', stroke: '#fb3', width: 1, dash: [6, 4] },
          { label: 'damage', stroke: '#f44', width: 1, dash: [6, 4] },
        ],
        legend: { show: false },
        hooks: { draw: [cursorHook(this)] },
      },
      [[], [], [], []],
      box,
    );
    return { box, plot, key: '' };
  }

  /**
   * Redraw: `trainees` [{user, name}] in order, their data from `series` (a ForceSeries) with
   * `limits` {warningN, damageN}; `cursorS` a replay's position (s, null: none); `follow` the
   * followed trainee's id or null.
   */
  update({ trainees, series, limits, cursorS = null, follow = null }) {
    const wanted = new Set(trainees.map((t) => t.user));
    for (const [user, chart] of this.charts)
      if (!wanted.has(user)) {
        chart.plot.destroy();
        chart.box.remove();
        this.charts.delete(user);
      }
    this.limits = limits;
    const cursorMoved = cursorS !== this.cursorS;
    this.cursorS = cursorS;
    for (const { user, name } of trainees) {
      let chart = this.charts.get(user);
      if (!chart) {
        chart = this._chart(user, name);
        this.charts.set(user, chart);
      }
      const { t } = series.of(user);
      const key = `${t.length} ${t.at(-1)} ${t[0]} ${series.lastTimeS} ${limits.warningN} ${limits.damageN}`;
      Object.assign(chart.box.dataset, {
        warningN: String(limits.warningN),
        damageN: String(limits.damageN),
        followed: String(user === follow),
        points: String(t.length),
      });
      if (key !== chart.key) {
        chart.key = key;
        chart.plot.setData(series.chartData(user, limits));
      } else if (cursorMoved) chart.plot.redraw(false);
    }
    this.empty.hidden = this.charts.size > 0;
  }

  /** What a test reads: each chart's data as drawn. */
  data() {
    return Object.fromEntries([...this.charts].map(([user, c]) => [user, c.plot.data.map((s) => Array.from(s))]));
  }
}
