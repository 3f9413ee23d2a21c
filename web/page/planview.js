// A plan on the map: the trajectory coloured by speed (the slots' segments
// in one pane, the element the tests know as data-testid="trajectory" with
// data-vertices = N + 1), one hover marker per sensing slot with its
// target's SNR against the threshold, and the mission items numbered as the
// vehicle sees them.

const L = window.L;

// A colour scale readable on the light map (dark blue → teal → orange).
const STOPS = [[0x1e, 0x3a, 0x8a], [0x0f, 0x76, 0x6e], [0xb4, 0x53, 0x09], [0xb9, 0x1c, 0x1c]];

/** The scale's colour at t ∈ [0, 1]. */
export function speedColor(t) {
  const x = Math.max(0, Math.min(1, t)) * (STOPS.length - 1);
  const i = Math.min(STOPS.length - 2, Math.floor(x));
  const f = x - i;
  const c = STOPS[i].map((a, k) => Math.round(a + f * (STOPS[i + 1][k] - a)));
  return `rgb(${c.join(',')})`;
}

/** [slowest, fastest] speed of a plan's slots, m/s. */
export function speedRange(plan) {
  const v = plan.slots.map((s) => Math.hypot(s.velocity[0], s.velocity[1]));
  return [Math.min(...v), Math.max(...v)];
}

/** q[0..N]: each slot's start position, then the end. */
export function vertices(plan) {
  return [...plan.slots.map((s) => s.position), plan.end];
}

/** The hover markers' data: one per sensing slot. */
export function hovers(plan, sc) {
  const out = [];
  for (const t of plan.targets) {
    const st = sc && sc.targets.find((x) => x.name === t.name);
    for (const n of t.sensing_slots) {
      out.push({ target: t.name, slot: n, position: plan.slots[n - 1].position, snr: t.snr_db, threshold: st ? st.snr_min_db : null });
    }
  }
  return out;
}

/**
 * Draws the plan into `layer`; the trajectory's segments go to the pane
 * `pane` (one per plan shown), whose element carries the test hook.
 */
export function drawPlan(view, plan, sc, layer, { pane = 'trajectory', testid = 'trajectory', dashed = false, range = speedRange(plan) } = {}) {
  const { map, proj } = view;
  const q = vertices(plan);
  const paneEl = map.getPane(pane) || map.createPane(pane);
  paneEl.setAttribute('data-testid', testid);
  paneEl.setAttribute('data-vertices', String(q.length));
  paneEl.setAttribute('data-scheme', plan.scheme);
  paneEl.setAttribute('role', 'img');
  paneEl.setAttribute('aria-label', `${plan.scheme} trajectory: ${q.length} waypoints, coloured by speed`);
  for (let n = 1; n < q.length; n++) {
    const v = plan.slots[n - 1].velocity;
    const speed = Math.hypot(v[0], v[1]);
    L.polyline([proj.toLatLng(q[n - 1]), proj.toLatLng(q[n])], {
      pane, color: speedColor((speed - range[0]) / Math.max(1e-9, range[1] - range[0])), weight: dashed ? 3 : 5, opacity: 0.95,
      dashArray: dashed ? '6 6' : null, lineCap: 'round', interactive: false,
    }).addTo(layer);
  }
  if (dashed) return;
  for (const h of hovers(plan, sc)) {
    const ok = h.threshold === null || h.snr >= h.threshold;
    const title = `hover ${h.target}, slot ${h.slot}: SNR ${h.snr.toFixed(2)} dB` + (h.threshold === null ? '' : ` ${ok ? '≥' : '<'} ${h.threshold} dB threshold`);
    const m = L.marker(proj.toLatLng(h.position), {
      icon: L.divIcon({ className: `hover-marker ${ok ? 'ok' : 'short'}`, html: '<span>H</span>', iconSize: [40, 40], iconAnchor: [20, 20] }),
      title, alt: title, keyboard: true, zIndexOffset: 0,
    }).addTo(layer);
    const mark = () => {
      const e = m.getElement();
      if (!e) return;
      e.setAttribute('data-testid', 'hover-marker');
      e.setAttribute('data-target', h.target);
      e.setAttribute('data-slot', String(h.slot));
      e.setAttribute('data-east', String(h.position[0]));
      e.setAttribute('data-north', String(h.position[1]));
      e.setAttribute('aria-label', title);
    };
    m.on('add', mark);
    mark();
  }
}

/** The users' achieved rates and the targets' SNRs as labels beside their points. */
export function drawFigures(view, plan, sc, layer) {
  const label = (pos, text, ok) =>
    L.tooltip({ permanent: true, direction: 'right', offset: [14, 0], className: `figure-label ${ok ? 'ok' : 'short'}`, interactive: false })
      .setLatLng(view.proj.toLatLng(pos)).setContent(text).addTo(layer);
  for (const u of plan.users) {
    const su = sc.users.find((x) => x.name === u.name);
    if (su) label(su.position, `${u.rate_bps_hz.toFixed(2)} bps/Hz`, u.rate_bps_hz >= su.min_rate_bps_hz - 1e-6);
  }
  for (const t of plan.targets) {
    const st = sc.targets.find((x) => x.name === t.name);
    if (st) label(st.position, `${t.snr_db.toFixed(1)} dB`, t.snr_db >= st.snr_min_db);
  }
}

/** Removes a pane's test hook (the plan is gone). */
export function clearPane(view, pane) {
  const p = view.map.getPane(pane);
  if (p) {
    p.removeAttribute('data-testid');
    p.removeAttribute('data-vertices');
  }
}

const NAMES = { 16: 'WAYPOINT', 19: 'LOITER_TIME', 21: 'LAND', 22: 'TAKEOFF', 20: 'RTL', 178: 'DO_CHANGE_SPEED', 177: 'DO_JUMP', 93: 'DELAY' };

/** The command's name. */
export function commandName(c) {
  return NAMES[c] || `CMD ${c}`;
}

/** The mission's positioned items as small numbered dots (their seq as the vehicle counts). */
export function drawItems(view, mission, layer, toEnu) {
  const { proj } = view;
  for (const it of mission.items) {
    if (it.seq === 0 || (it.x === 0 && it.y === 0)) continue;
    const p = toEnu(it.x / 1e7, it.y / 1e7);
    const c = L.circleMarker(proj.toLatLng(p), { radius: 3, color: '#111827', weight: 1, fillColor: '#ffffff', fillOpacity: 1 }).addTo(layer);
    c.bindTooltip(`#${it.seq} ${commandName(it.command)}`, { direction: 'top' });
  }
}
