// Live charts of the server's figures (SPEC §7.10 `stats`), one uPlot per figure, over the
// last few minutes. Fed one stats message at a time.
import uPlot from 'uplot';
import 'uplot/dist/uPlot.min.css';

export const FIGURES = [
  { key: 'tick_ms', label: 'tick time', unit: 'ms', colour: '#7cf' },
  { key: 'physics_hz', label: 'physics rate', unit: 'Hz', colour: '#3c3' },
  { key: 'active_nodes', label: 'active nodes', unit: '', colour: '#fb3' },
  { key: 'bytes_out_per_s', label: 'bytes out', unit: 'B/s', colour: '#f6a' },
];

const WINDOW = 300;

/** 1234567 → "1.2M": short axis labels. */
export function si(value) {
  const abs = Math.abs(value);
  for (const [scale, suffix] of [
    [1e9, 'G'],
    [1e6, 'M'],
    [1e3, 'k'],
  ]) {
    if (abs >= scale) return `${+(value / scale).toPrecision(3)}${suffix}`;
  }
  return `${+value.toPrecision(3)}`;
} // points kept (about 5 minutes at 1 stats/s)

export class Charts {
  constructor(element) {
    this.element = element;
    this.time = [];
    this.series = Object.fromEntries(FIGURES.map((f) => [f.key, []]));
    this.plots = FIGURES.map((f) => {
      const box = document.createElement('div');
      box.className = 'chart';
      box.dataset.figure = f.key;
      element.appendChild(box);
      return new uPlot(
        {
          width: 360,
          height: 160,
          title: `${f.label}${f.unit ? ` (${f.unit})` : ''}`,
          scales: { x: { time: true } },
          axes: [
            { stroke: '#aab', grid: { stroke: '#333a48' } },
            { stroke: '#aab', grid: { stroke: '#333a48' }, size: 56, values: (_u, ticks) => ticks.map(si) },
          ],
          series: [{}, { label: f.label, stroke: f.colour, width: 1.5, fill: `${f.colour}22` }],
          legend: { show: false },
        },
        [[], []],
        box,
      );
    });
    this.points = 0;
  }

  clear() {
    this.time.length = 0;
    for (const list of Object.values(this.series)) list.length = 0;
    this._redraw();
  }

  push(stats, when = Date.now() / 1000) {
    this.time.push(when);
    for (const f of FIGURES) this.series[f.key].push(stats[f.key]);
    if (this.time.length > WINDOW) {
      this.time.shift();
      for (const list of Object.values(this.series)) list.shift();
    }
    this.points++;
    this._redraw();
  }

  _redraw() {
    FIGURES.forEach((f, i) => {
      this.plots[i].setData([this.time.slice(), this.series[f.key].slice()]);
    });
  }
}
