// The scenario on the map and in the side panel: start, end, users and
// targets as draggable, keyboard-focusable markers (a drag ends on the
// nearest 0.1 m); a user's rate and a target's SNR threshold in the panel.
// Every change updates the scenario object the page sends to POST /v1/plans.

const L = window.L;

const round1 = (x) => Math.round(x * 10) / 10;

function icon(kind, text) {
  return L.divIcon({ className: `pt pt-${kind}`, html: `<span>${text}</span>`, iconSize: [28, 28], iconAnchor: [14, 14] });
}

function esc(s) {
  return String(s).replace(/[&<>"']/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;', "'": '&#39;' })[c]);
}

/** Puts `sc` on the map; `onChange()` after each edit. Returns the layer. */
export function drawScenario(view, sc, layer, onChange) {
  const { proj } = view;
  layer.clearLayers();
  const point = (kind, label, title, get, set) => {
    const m = L.marker(proj.toLatLng(get()), { icon: icon(kind, esc(label)), draggable: true, title, alt: title, keyboard: true, zIndexOffset: 1000 }).addTo(layer);
    const mark = () => {
      const el = m.getElement();
      if (!el) return;
      const [e, n] = get();
      el.setAttribute('data-testid', kind);
      el.setAttribute('data-name', label);
      el.setAttribute('data-east', String(e));
      el.setAttribute('data-north', String(n));
      el.setAttribute('aria-label', `${title}: east ${e} m, north ${n} m (drag, or arrow keys: 1 m, Shift 10 m)`);
    };
    // The keyboard moves a focused point: arrows 1 m, with Shift 10 m.
    const keys = { ArrowLeft: [-1, 0], ArrowRight: [1, 0], ArrowUp: [0, 1], ArrowDown: [0, -1] };
    const onKey = (ev) => {
      const d = keys[ev.key];
      if (!d) return;
      ev.preventDefault();
      ev.stopPropagation();
      const k = ev.shiftKey ? 10 : 1;
      const [e, n] = get();
      set([round1(e + k * d[0]), round1(n + k * d[1])]);
      m.setLatLng(proj.toLatLng(get()));
      m.fire('drag');
      mark();
      onChange();
    };
    m.on('add', () => {
      mark();
      m.getElement().addEventListener('keydown', onKey);
    });
    if (m.getElement()) {
      mark();
      m.getElement().addEventListener('keydown', onKey);
    }
    m.on('dragend', () => {
      const [e, n] = proj.fromLatLng(m.getLatLng());
      set([round1(e), round1(n)]);
      m.setLatLng(proj.toLatLng(get()));
      mark();
      onChange();
    });
    return m;
  };
  const ms = sc.mission;
  point('start', 'S', 'start', () => ms.start, (p) => (ms.start = p));
  point('end', 'E', 'end', () => ms.end, (p) => (ms.end = p));
  for (const u of sc.users) point('user', u.name, `user ${u.name}`, () => u.position, (p) => (u.position = p));
  for (const t of sc.targets) {
    const disc = L.circle(proj.toLatLng(t.position), { radius: t.hover_radius_m, color: '#b45309', weight: 1, fill: false, interactive: false }).addTo(layer);
    const m = point('target', t.name, `target ${t.name}`, () => t.position, (p) => (t.position = p));
    m.on('drag', () => disc.setLatLng(m.getLatLng()));
  }
  return layer;
}

/** The side panel's editors: one rate per user, one SNR threshold per target. */
export function drawEditors(el, sc, onChange) {
  el.replaceChildren();
  const row = (label, value, unit, min, max, step, set) => {
    const id = `ed-${Math.random().toString(36).slice(2)}`;
    const p = document.createElement('p');
    p.className = 'editor';
    const l = document.createElement('label');
    l.htmlFor = id;
    l.textContent = label;
    const i = document.createElement('input');
    Object.assign(i, { id, type: 'number', value: String(value), min: String(min), max: String(max), step: String(step) });
    i.addEventListener('change', () => {
      const v = Number(i.value);
      if (Number.isFinite(v) && v >= min && v <= max) {
        set(v);
        i.removeAttribute('aria-invalid');
        onChange();
      } else {
        i.setAttribute('aria-invalid', 'true');
      }
    });
    const u = document.createElement('span');
    u.textContent = unit;
    p.append(l, i, u);
    el.append(p);
  };
  for (const u of sc.users) row(`${u.name} rate`, u.min_rate_bps_hz, 'bps/Hz', 0, 100, 0.1, (v) => (u.min_rate_bps_hz = v));
  for (const t of sc.targets) row(`${t.name} SNR threshold`, t.snr_min_db, 'dB', -200, 200, 0.5, (v) => (t.snr_min_db = v));
}
