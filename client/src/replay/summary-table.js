// The session's assessment on the replay view (session-summary.js computes it): a table with
// each trainee's metrics, their task attempts passed of tried with each attempt's criteria, and
// a small learning curve (each attempt's peak force against the damage line).
import { userColour } from '../state/room-state.js';
import { escapeHtml } from '../ui/users.js';
import { curvePoints, SUMMARY_COLUMNS, traineeSummaries } from './session-summary.js';

const CURVE_W = 160;
const CURVE_H = 40;

function curveSvg(row) {
  if (row.curve.length === 0) return '';
  const { points, damageY } = curvePoints(row.curve, row.damageN, { width: CURVE_W, height: CURVE_H });
  const line = points.map((p) => `${p.x},${p.y}`).join(' ');
  const dots = points
    .map((p) => `<circle cx="${p.x}" cy="${p.y}" r="3" class="attempt-dot" data-passed="${p.passed}"></circle>`)
    .join('');
  const damage =
    damageY === null ? '' : `<line class="spark-damage" x1="0" x2="${CURVE_W}" y1="${damageY}" y2="${damageY}"></line>`;
  return `<svg class="curve" width="${CURVE_W + 8}" height="${CURVE_H + 8}" viewBox="-4 -4 ${CURVE_W + 8} ${CURVE_H + 8}" role="img" aria-label="peak force per attempt">${damage}<polyline class="spark-line" points="${line}"></polyline>${dots}</svg>`;
}

function rowHtml(row) {
  const attempts = row.attempts
    .map(
      (a) =>
        `<li data-passed="${a.passed}">#${a.number} ${escapeHtml(a.task)} ${a.open ? '(open) ' : ''}${a.passed ? 'passed' : 'failed'}: ${escapeHtml(a.text)}</li>`,
    )
    .join('');
  const tried = row.tried
    ? `<details><summary>${row.passed} of ${row.tried} passed</summary><ul>${attempts}</ul></details>`
    : '–';
  return `<tr data-user="${row.user}"><td style="color:${userColour(row.user).css}">${escapeHtml(row.name)}</td>${row.cells.map((c) => `<td>${c}</td>`).join('')}<td>${tried}</td><td>${curveSvg(row)}</td></tr>`;
}

/** Fill `element` with the assessment's table (null: empty). */
export function renderSummary(element, assessment) {
  const rows = traineeSummaries(assessment);
  if (!assessment) {
    element.innerHTML = '';
    return;
  }
  const limits = assessment.limits ?? {};
  const task = assessment.task ? ` · task: ${escapeHtml(assessment.task.title ?? assessment.task.name)}` : '';
  const head = SUMMARY_COLUMNS.map(([, label]) => `<th>${label}</th>`).join('');
  element.innerHTML = `<p class="hint">limits: warning ${limits.warning_n} N · damage ${limits.damage_n} N${limits.source ? ` (${escapeHtml(limits.source)})` : ''}${task}</p>
    <div class="table-scroll"><table><thead><tr><th>trainee</th>${head}<th>attempts</th><th>learning curve</th></tr></thead>
    <tbody>${rows.map(rowHtml).join('') || '<tr><td>no trainee assessed</td></tr>'}</tbody></table></div>`;
}
