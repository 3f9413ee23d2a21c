// Small SVG line charts, drawn by hand (no library): the per-slot speed,
// propulsion and transmit power of a plan (the data of `plan --plots`), and
// the job's objective as it falls.

const NS = 'http://www.w3.org/2000/svg';

function el(name, attrs, parent) {
  const e = document.createElementNS(NS, name);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, String(v));
  if (parent) parent.append(e);
  return e;
}

function fmt(v) {
  const a = Math.abs(v);
  if (a !== 0 && (a < 0.01 || a >= 1e5)) return v.toExponential(1);
  return a < 10 ? v.toFixed(2) : v.toFixed(1);
}

/**
 * Draws `series` ([{name, color, points: [[x, y]…]}]) into the <svg> `svg`
 * (its viewBox 0 0 320 140), with axis labels.
 */
export function lineChart(svg, series, { xLabel = '', yLabel = '' } = {}) {
  svg.replaceChildren();
  svg.setAttribute('viewBox', '0 0 320 140');
  const W = 320, H = 140, l = 44, r = 8, t = 16, b = 24;
  const pts = series.flatMap((s) => s.points);
  if (pts.length === 0) return;
  let [x0, x1] = [Math.min(...pts.map((p) => p[0])), Math.max(...pts.map((p) => p[0]))];
  let [y0, y1] = [Math.min(...pts.map((p) => p[1])), Math.max(...pts.map((p) => p[1]))];
  if (x1 === x0) x1 = x0 + 1;
  if (y1 === y0) {
    y0 -= Math.abs(y0) * 0.01 + 1e-9;
    y1 += Math.abs(y1) * 0.01 + 1e-9;
  }
  const X = (x) => l + ((x - x0) / (x1 - x0)) * (W - l - r);
  const Y = (y) => H - b - ((y - y0) / (y1 - y0)) * (H - t - b);
  el('rect', { x: l, y: t, width: W - l - r, height: H - t - b, class: 'chart-frame' }, svg);
  for (const y of [y0, (y0 + y1) / 2, y1]) {
    el('text', { x: l - 4, y: Y(y) + 4, 'text-anchor': 'end', class: 'chart-tick' }, svg).textContent = fmt(y);
  }
  for (const [x, anchor] of [[x0, 'start'], [x1, 'end']]) {
    el('text', { x: X(x), y: H - b + 14, 'text-anchor': anchor, class: 'chart-tick' }, svg).textContent = Number.isInteger(x) ? String(x) : fmt(x);
  }
  el('text', { x: (l + W - r) / 2, y: H - 2, 'text-anchor': 'middle', class: 'chart-label' }, svg).textContent = xLabel;
  el('text', { x: l, y: 11, class: 'chart-label' }, svg).textContent = yLabel;
  series.forEach((s, i) => {
    const d = s.points.map((p, j) => `${j ? 'L' : 'M'}${X(p[0]).toFixed(1)},${Y(p[1]).toFixed(1)}`).join('');
    el('path', { d, fill: 'none', stroke: s.color, 'stroke-width': 1.8, class: 'chart-line' }, svg);
    if (series.length > 1) {
      el('text', { x: W - r - 4, y: t + 12 + 12 * i, 'text-anchor': 'end', fill: s.color, class: 'chart-label' }, svg).textContent = s.name;
    }
  });
}

/** Speed (m/s), propulsion and transmit power (W) per slot of a plan. */
export function slotSeries(plan) {
  const speed = plan.slots.map((s) => [s.n, Math.hypot(s.velocity[0], s.velocity[1])]);
  const prop = plan.slots.map((s) => [s.n, s.propulsion_power_w]);
  const tx = plan.slots.map((s) => [s.n, s.transmit_power_w]);
  return { speed, prop, tx };
}
