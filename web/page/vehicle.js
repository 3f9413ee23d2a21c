// The vehicle panel: the links of GET /v1/vehicles, upload of the shown plan
// (after a confirmation) with its progress, mission start, and the vehicle
// live on the map (data-testid="vehicle") with its flown track over the
// planned one and how far it is ahead of or behind the slot schedule.

import { api, follow } from './api.js';
import { toEnu } from './geo.js';

const L = window.L;

/** The planned time (s) at the point of the path nearest p, searching from segment `from`. */
export function scheduleAt(q, slotS, p, from = 0) {
  let best = { d: Infinity, t: 0, i: from };
  for (let i = Math.max(0, from); i < q.length - 1; i++) {
    const [ax, ay] = q[i], [bx, by] = q[i + 1];
    const dx = bx - ax, dy = by - ay;
    const l2 = dx * dx + dy * dy;
    const f = l2 > 0 ? Math.max(0, Math.min(1, ((p[0] - ax) * dx + (p[1] - ay) * dy) / l2)) : 0;
    const d = Math.hypot(ax + f * dx - p[0], ay + f * dy - p[1]);
    if (d < best.d - 1e-9) best = { d, t: (i + f) * slotS, i };
  }
  return best;
}

export class VehiclePanel {
  constructor(view, ui) {
    this.view = view;
    this.ui = ui;
    this.layer = L.layerGroup().addTo(view.map);
    this.track = [];
    this.plan = null;
    this.planId = null;
    this.origin = null;
    this.es = null;
    this.marker = null;
    ui.select.addEventListener('change', () => this.connect(ui.select.value));
    ui.upload.addEventListener('click', () => this.confirmUpload());
    ui.confirm.addEventListener('click', () => this.upload());
    ui.abort.addEventListener('click', () => ui.dialog.close());
    ui.start.addEventListener('click', () => this.start());
  }

  async load() {
    try {
      const { vehicles } = await api.vehicles();
      this.ui.select.replaceChildren(...vehicles.map((v) => new Option(`${v.name} (${v.url})`, v.name)));
      this.ui.select.disabled = vehicles.length === 0;
      this.ui.status.textContent = vehicles.length ? '' : 'no vehicles (serve --vehicle NAME=URL)';
      if (vehicles.length) this.connect(vehicles[0].name);
    } catch (e) {
      this.ui.status.textContent = e.message;
    }
    this.refresh();
  }

  /** The plan shown (its id, plan.json, the scenario's origin). */
  setPlan(id, plan, origin) {
    this.planId = id;
    this.plan = plan;
    this.origin = origin;
    this.resetTrack();
    this.refresh();
  }

  resetTrack() {
    this.track = [];
    this.t0 = null;
    this.seg = 0;
    this.layer.clearLayers();
    this.marker = null;
    this.line = null;
  }

  refresh() {
    const connected = this.name && this.view_ && this.view_.connected;
    this.ui.upload.disabled = !(connected && this.planId);
    this.ui.start.disabled = !(connected && this.uploaded);
  }

  connect(name) {
    if (this.es) this.es.close();
    this.name = name;
    this.uploaded = false;
    this.es = follow(`/v1/vehicles/${encodeURIComponent(name)}/events`, {
      telemetry: (v) => this.telemetry(v),
      upload: (u) => this.uploadEvent(u),
      mission: (m) => {
        this.ui.status.textContent = `mission ${m.kind || ''} ${m.state}${m.error ? ': ' + m.error : ''}`;
      },
    });
  }

  telemetry(v) {
    this.view_ = v;
    const parts = [v.connected ? 'connected' : 'not connected'];
    if (v.autopilot) parts.push(v.autopilot);
    if (v.armed != null) parts.push(v.armed ? 'armed' : 'disarmed');
    if (v.mission_count != null) parts.push(`${v.mission_count} items`);
    this.ui.link.textContent = parts.join(' · ');
    this.refresh();
    if (!v.position || !this.origin) return;
    const p = toEnu(this.origin, v.position.lat, v.position.lon, v.position.alt_m);
    this.show(p, v.position.alt_m);
  }

  show(p, alt) {
    const ll = this.view.proj.toLatLng(p);
    if (!this.marker) {
      this.marker = L.marker(ll, {
        icon: L.divIcon({ className: 'vehicle', html: '<span>✈</span>', iconSize: [26, 26], iconAnchor: [13, 13] }),
        title: 'vehicle', alt: 'vehicle', keyboard: true, zIndexOffset: 2000,
      }).addTo(this.layer);
      if (!this.view.map.getPane('flown')) this.view.map.createPane('flown').style.zIndex = 460;
      this.line = L.polyline([], { pane: 'flown', color: '#7c3aed', weight: 2.5, interactive: false }).addTo(this.layer);
    }
    this.marker.setLatLng(ll);
    this.track.push(p);
    this.line.addLatLng(ll);
    const el = this.marker.getElement();
    if (el) {
      el.setAttribute('data-testid', 'vehicle');
      el.setAttribute('data-east', p[0].toFixed(2));
      el.setAttribute('data-north', p[1].toFixed(2));
      el.setAttribute('data-samples', String(this.track.length));
      el.setAttribute('aria-label', `vehicle at east ${p[0].toFixed(1)} m, north ${p[1].toFixed(1)} m, ${alt.toFixed(1)} m up`);
    }
    this.schedule(p);
  }

  schedule(p) {
    if (!this.plan) return;
    const q = [...this.plan.slots.map((s) => s.position), this.plan.end];
    if (this.t0 == null) {
      if (Math.hypot(p[0] - q[0][0], p[1] - q[0][1]) < 2) {
        this.ui.schedule.textContent = 'at the start';
        return;
      }
      this.t0 = performance.now();
    }
    const at = scheduleAt(q, this.plan.slot_s, p, Math.max(0, this.seg - 2));
    this.seg = at.i;
    const flown = (performance.now() - this.t0) / 1000;
    const dt = at.t - flown;
    this.ui.schedule.textContent = `${Math.abs(dt).toFixed(1)} s ${dt >= 0 ? 'ahead of' : 'behind'} the slot schedule (slot ${Math.min(this.plan.slots.length, Math.floor(at.t / this.plan.slot_s) + 1)}), ${at.d.toFixed(1)} m off the path`;
  }

  confirmUpload() {
    this.ui.confirmText.textContent = `Upload plan ${this.planId} (${this.plan ? this.plan.scheme : ''}, ${this.plan ? this.plan.slots.length : 0} slots) to ${this.name}? It replaces the vehicle's mission.`;
    this.ui.dialog.showModal();
  }

  async upload() {
    this.ui.dialog.close();
    this.uploaded = false;
    this.refresh();
    this.ui.progress.value = 0;
    try {
      const { id } = await api.upload(this.name, this.planId);
      this.uploadId = id;
      this.ui.status.textContent = 'upload queued';
    } catch (e) {
      this.ui.status.textContent = e.message;
    }
  }

  uploadEvent(u) {
    if (this.uploadId && u.id !== this.uploadId) return;
    this.ui.progress.value = u.progress;
    this.ui.status.textContent = `upload ${u.state}${u.error ? ': ' + u.error : ''}`;
    if (u.state === 'verified') {
      this.uploaded = true;
      this.ui.progress.setAttribute('data-state', 'verified');
    }
    this.refresh();
  }

  async start() {
    try {
      this.resetTrack();
      await api.start(this.name);
      this.ui.status.textContent = 'start sent';
    } catch (e) {
      this.ui.status.textContent = e.message;
    }
  }
}
