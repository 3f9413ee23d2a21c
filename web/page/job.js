// A plan job followed through its event stream (GET /v1/plans/ID/events):
// the phase and round, the progress bar, the live chart of the objective
// and its gap to the bound; cancel with DELETE.

import { api, follow } from './api.js';
import { lineChart } from './charts.js';

const PHASES = ['lower_bound', 'initial_point', 'search', 'p2', 'p4', 'alternation', 'assemble'];
const FINAL = ['succeeded', 'failed', 'cancelled', 'interrupted'];

/** Follows job `id`; `onFinal(state)` once it ends. Returns a stop function. */
export function followJob(id, ui, onFinal) {
  const points = [];
  let finished = false;
  ui.bar.value = 0;
  ui.bar.removeAttribute('data-state');
  ui.cancel.disabled = false;
  ui.phase.textContent = 'queued';
  ui.chart.replaceChildren();
  const progress = (p) => {
    const i = PHASES.indexOf(p.phase);
    ui.bar.value = Math.max(ui.bar.value, i < 0 ? 0.05 : (i + 1) / (PHASES.length + 1));
    const parts = [p.phase || 'starting'];
    if (p.round != null) parts.push(`round ${p.round}`);
    if (p.sca_round != null) parts.push(`SCA ${p.sca_round}`);
    if (p.objective_w != null) parts.push(`${p.objective_w.toFixed(3)} W`);
    if (p.gap_to_bound != null) parts.push(`gap ${(100 * p.gap_to_bound).toFixed(2)} %`);
    ui.phase.textContent = parts.join(' · ');
    if (p.objective_w != null) {
      points.push([points.length + 1, p.objective_w]);
      const series = [{ name: 'objective W', color: '#1e3a8a', points }];
      if (p.lower_bound_w != null) series.push({ name: 'bound W', color: '#b45309', points: points.map(([x]) => [x, p.lower_bound_w]) });
      lineChart(ui.chart, series, { xLabel: 'progress event', yLabel: 'average power, W' });
    }
  };
  const end = (state, es) => {
    if (finished) return;
    finished = true;
    if (es) es.close();
    ui.cancel.disabled = true;
    ui.bar.value = state === 'succeeded' ? 1 : ui.bar.value;
    ui.bar.setAttribute('data-state', state);
    ui.phase.textContent = `${state}${ui.phase.textContent ? ' · ' + ui.phase.textContent : ''}`;
    onFinal(state);
  };
  const es = follow(`/v1/plans/${encodeURIComponent(id)}/events`, {
    progress: (p) => progress(p),
    state: (s, src) => {
      if (FINAL.includes(s.state)) end(s.state, src);
      else ui.phase.textContent = s.state;
    },
  }, async () => {
    // The stream closed for good (the job is gone or the service stopped).
    if (finished) return;
    try {
      const j = await api.job(id);
      if (FINAL.includes(j.state)) end(j.state);
    } catch (e) {
      end('failed');
    }
  });
  ui.cancel.onclick = () => api.cancel(id).catch((e) => (ui.phase.textContent = e.message));
  return () => {
    finished = true;
    es.close();
  };
}
