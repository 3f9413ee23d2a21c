// The page's entry: wires the map, the scenario editor, the job, the plan
// view and the vehicle panel. `/?token=TOKEN` has set the cookie (the token
// is then taken out of the address bar); `#plan=ID` opens a job.

import { api, fileUrl } from './api.js';
import { lineChart, slotSeries } from './charts.js';
import { toEnu } from './geo.js';
import { followJob } from './job.js';
import { createMap, drawGrid, extent, fit } from './map.js';
import { clearPane, commandName, drawFigures, drawItems, drawPlan, speedColor, speedRange, vertices } from './planview.js';
import { drawEditors, drawScenario } from './scenario.js';
import { VehiclePanel } from './vehicle.js';

const L = window.L;
const $ = (id) => document.getElementById(id);

const tiles = document.querySelector('meta[name="isac-tiles"]').content || null;
const view = createMap($('map'), tiles);
const layers = {
  scenario: L.layerGroup().addTo(view.map),
  plan: L.layerGroup().addTo(view.map),
  compare: L.layerGroup().addTo(view.map),
  items: L.layerGroup().addTo(view.map),
};
const state = { sc: null, slots: 0, id: null, plan: null, stop: null };
const vehicle = new VehiclePanel(view, {
  select: $('vehicle-select'), link: $('vehicle-link'), upload: $('upload'), progress: $('upload-bar'),
  start: $('start'), status: $('vehicle-status'), schedule: $('schedule'), dialog: $('confirm-upload'),
  confirmText: $('confirm-text'), confirm: $('confirm-yes'), abort: $('confirm-no'),
});
const jobUi = { bar: $('job-bar'), phase: $('job-phase'), chart: $('job-chart'), cancel: $('cancel') };

// The map shows the scenario (and plan) whole, also after a resize (a
// phone turned, a window made narrower).
let shown = null;
function fitTo(ext) {
  shown = ext;
  fit(view, ext);
}
view.map.on('resize', () => shown && fit(view, shown));

function status(text, error = false) {
  $('status').textContent = text;
  $('status').classList.toggle('error', error);
}

function edited() {
  status('scenario edited: plan again to see the change');
}

function showScenario(sc, slots, { refit = true } = {}) {
  state.sc = sc;
  state.slots = slots;
  view.proj.setOrigin(sc.origin);
  $('scenario-name').textContent = `${sc.mission.name}: N = ${slots} slots of ${sc.mission.slot_s} s, ${sc.users.length} users, ${sc.targets.length} targets, ${sc.mission.altitude_m} m up`;
  drawScenario(view, sc, layers.scenario, edited);
  drawEditors($('editors'), sc, edited);
  const ext = extent(sc);
  if (!tiles) drawGrid(view, ext);
  if (refit) fitTo(ext);
  $('plan').disabled = false;
}

function clearPlan() {
  for (const k of ['plan', 'compare', 'items']) layers[k].clearLayers();
  clearPane(view, 'trajectory');
  clearPane(view, 'compare');
  state.plan = null;
  $('compare').disabled = true;
  $('compare-table').tBodies[0].replaceChildren();
}

function cell(tr, text) {
  const td = document.createElement('td');
  td.textContent = text;
  tr.append(td);
}

function summary(plan, job) {
  const avg = job && job.average_power_w != null ? job.average_power_w : plan.average_power_w;
  const ap = $('average-power');
  ap.textContent = avg.toFixed(3);
  ap.dataset.value = String(avg);
  $('split').textContent = `${plan.propulsion_power_w.toFixed(3)} W / ${plan.transmit_power_w.toFixed(4)} W`;
  $('lower-bound').textContent = plan.lower_bound_w != null ? plan.lower_bound_w.toFixed(3) : '–';
  $('gap').textContent = plan.gap_to_bound != null ? `${(100 * plan.gap_to_bound).toFixed(2)} %` : '–';
  $('feasible').textContent = plan.feasible ? 'yes' : `no: ${plan.violations.join('; ')}`;
  const tb = $('targets-table').tBodies[0];
  tb.replaceChildren();
  for (const t of plan.targets) {
    const th = state.sc && state.sc.targets.find((x) => x.name === t.name);
    const tr = tb.insertRow();
    cell(tr, t.name);
    cell(tr, t.snr_db.toFixed(2));
    cell(tr, th ? String(th.snr_min_db) : '–');
    cell(tr, t.sensing_slots.join(', '));
    if (th && t.snr_db < th.snr_min_db) tr.className = 'short';
  }
  const ub = $('users-table').tBodies[0];
  ub.replaceChildren();
  for (const u of plan.users) {
    const su = state.sc && state.sc.users.find((x) => x.name === u.name);
    const tr = ub.insertRow();
    cell(tr, u.name);
    cell(tr, u.rate_bps_hz.toFixed(3));
    cell(tr, su ? `≥ ${su.min_rate_bps_hz}` : '–');
  }
  const [v0, v1] = speedRange(plan);
  $('legend').replaceChildren(...[0, 0.25, 0.5, 0.75, 1].map((f) => {
    const s = document.createElement('span');
    s.className = 'swatch';
    // CSSOM, which the CSP allows (no inline style attribute).
    s.style.setProperty('--swatch', speedColor(f));
    s.textContent = `${(v0 + f * (v1 - v0)).toFixed(1)} m/s`;
    return s;
  }));
  const { speed, prop, tx } = slotSeries(plan);
  lineChart($('chart-speed'), [{ name: 'speed', color: '#1e3a8a', points: speed }], { xLabel: 'slot n', yLabel: 'speed, m/s' });
  lineChart($('chart-prop'), [{ name: 'propulsion', color: '#0f766e', points: prop }], { xLabel: 'slot n', yLabel: 'propulsion power, W' });
  lineChart($('chart-tx'), [{ name: 'transmit', color: '#b45309', points: tx }], { xLabel: 'slot n', yLabel: 'transmit power, W' });
  const files = [['plan.json', 'plan.json'], ['mission.json', 'mission.json'], ['mission.plan', '.plan (QGC)'], ['mission.waypoints', '.waypoints']];
  $('downloads').replaceChildren(...files.map(([f, label]) => {
    const a = document.createElement('a');
    a.href = fileUrl(state.id, f);
    a.download = `${plan.scenario}-${plan.scheme}-${f}`;
    a.textContent = `Download ${label}`;
    a.className = 'button';
    return a;
  }));
}

function items(mission) {
  const ol = $('items-list');
  ol.replaceChildren(...mission.items.map((it) => {
    const li = document.createElement('li');
    li.textContent = `${commandName(it.command)}${it.slots ? ` (slots ${it.slots[0]}–${it.slots[1]})` : ''}`;
    return li;
  }));
  drawItems(view, mission, layers.items, (lat, lon) => toEnu(state.sc.origin, lat, lon));
}

async function showPlan(id) {
  const [plan, job, mission] = await Promise.all([api.plan(id), api.job(id), api.mission(id)]);
  clearPlan();
  state.plan = plan;
  drawPlan(view, plan, state.sc, layers.plan);
  drawFigures(view, plan, state.sc, layers.plan);
  items(mission);
  summary(plan, job);
  const tr = $('compare-table').tBodies[0].insertRow();
  cell(tr, plan.scheme);
  cell(tr, plan.average_power_w.toFixed(3));
  cell(tr, plan.gap_to_bound != null ? `${(100 * plan.gap_to_bound).toFixed(2)} %` : '–');
  $('compare').disabled = false;
  vehicle.setPlan(id, plan, state.sc.origin);
  fitTo(extent(state.sc, vertices(plan)));
  status(`${plan.scenario}, ${plan.scheme}: ${plan.average_power_w.toFixed(3)} W on average, ${plan.slots.length} slots`);
  document.body.dataset.plan = id;
}

async function openJob(id) {
  if (state.stop) state.stop();
  state.id = id;
  history.replaceState(null, '', `/#plan=${encodeURIComponent(id)}`);
  delete document.body.dataset.plan;
  try {
    const { scenario, slots } = await api.scenarioOf(id);
    showScenario(scenario, slots, { refit: !state.plan });
    status(`job ${id}: following`);
    state.stop = followJob(id, jobUi, (final) => {
      if (final === 'succeeded') showPlan(id).catch((e) => status(e.message, true));
      else api.job(id).then((j) => status(`job ${id} ${final}${j.error ? ': ' + j.error : ''}`, final !== 'cancelled')).catch(() => {});
    });
  } catch (e) {
    status(e.message, true);
  }
}

async function plan() {
  $('scenario-error').textContent = '';
  try {
    const { id } = await api.submit(state.sc, $('scheme').value);
    clearPlan();
    await openJob(id);
  } catch (e) {
    $('scenario-error').textContent = e.message;
  }
}

async function compare() {
  const scheme = $('compare-scheme').value;
  $('compare').disabled = true;
  try {
    const { id } = await api.submit(state.sc, scheme);
    status(`comparing with ${scheme}…`);
    let j;
    do {
      await new Promise((r) => setTimeout(r, 400));
      j = await api.job(id);
    } while (!['succeeded', 'failed', 'cancelled', 'interrupted'].includes(j.state));
    if (j.state !== 'succeeded') throw new Error(`${scheme}: ${j.state}${j.error ? ': ' + j.error : ''}`);
    const p = await api.plan(id);
    layers.compare.clearLayers();
    drawPlan(view, p, state.sc, layers.compare, { pane: 'compare', testid: 'trajectory-compare', dashed: true, range: speedRange(state.plan) });
    const tr = $('compare-table').tBodies[0].insertRow();
    cell(tr, `${p.scheme} (dashed)`);
    cell(tr, p.average_power_w.toFixed(3));
    cell(tr, p.gap_to_bound != null ? `${(100 * p.gap_to_bound).toFixed(2)} %` : '–');
    status(`${p.scheme}: ${p.average_power_w.toFixed(3)} W against ${state.plan.average_power_w.toFixed(3)} W`);
  } catch (e) {
    status(e.message, true);
  } finally {
    $('compare').disabled = false;
  }
}

$('file').addEventListener('change', async () => {
  const f = $('file').files[0];
  if (!f) return;
  $('scenario-error').textContent = '';
  try {
    if (f.size > 1 << 20) throw new Error(`${f.name}: larger than 1 MB`);
    const { scenario, slots } = await api.checkToml(await f.text());
    clearPlan();
    showScenario(scenario, slots);
    status(`${f.name}: ${scenario.mission.name} loaded; drag points or edit values, then Plan`);
  } catch (e) {
    $('scenario-error').textContent = e.message;
  }
});
$('plan').addEventListener('click', plan);
$('compare').addEventListener('click', compare);

if (new URLSearchParams(location.search).has('token')) {
  history.replaceState(null, '', `/${location.hash}`);
}
vehicle.load();
const m = /^#plan=([^&]+)$/.exec(location.hash);
if (m) openJob(decodeURIComponent(m[1]));
document.body.dataset.ready = '1';
