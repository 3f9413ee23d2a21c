// The map: Leaflet with L.CRS.Simple (1 unit = 1 m, LatLng = [north, east])
// and an East/North metre grid around the scenario's origin; with
// `serve --tiles` the operator's tiles in Web Mercator instead, the same
// metres placed through geo.js. No other request leaves the page.

import { toEnu, toWgs84 } from './geo.js';

const L = window.L;

/** The map and its projection between [east, north] and Leaflet's LatLng. */
export function createMap(el, tiles) {
  const simple = !tiles;
  const map = L.map(el, {
    crs: simple ? L.CRS.Simple : L.CRS.EPSG3857,
    minZoom: simple ? -4 : 3,
    maxZoom: simple ? 6 : 20,
    zoomSnap: 0.25,
    attributionControl: !simple,
    keyboard: true,
  });
  let origin = { lat_deg: 0, lon_deg: 0, alt_amsl_m: 0 };
  const proj = {
    setOrigin(o) {
      origin = o;
    },
    origin: () => origin,
    toLatLng: ([e, n]) => (simple ? L.latLng(n, e) : L.latLng(...toWgs84(origin, e, n))),
    fromLatLng: (ll) => (simple ? [ll.lng, ll.lat] : toEnu(origin, ll.lat, ll.lng)),
  };
  if (!simple) {
    L.tileLayer(tiles, { maxZoom: 20, attribution: 'tiles: ' + new URL(tiles.replace(/\{[a-z]\}/g, 'a')).host }).addTo(map);
  }
  const grid = L.layerGroup().addTo(map);
  const scale = () => {
    const a = map.latLngToContainerPoint(proj.toLatLng([0, 0]));
    const b = map.latLngToContainerPoint(proj.toLatLng([100, 0]));
    el.dataset.pxPerM = (a.distanceTo(b) / 100).toFixed(6);
  };
  map.on('zoomend moveend resize', scale);
  map.setView([0, 0], 0);
  return { map, proj, grid, scale };
}

function gridStep(span) {
  for (const s of [10, 20, 25, 50, 100, 200, 250, 500, 1000, 2000, 5000, 10000]) {
    if (span / s <= 12) return s;
  }
  return 20000;
}

/** Grid lines every 10..10 000 m over [e0, e1] x [n0, n1], labelled in metres. */
export function drawGrid(view, [e0, n0, e1, n1]) {
  const { grid, proj } = view;
  grid.clearLayers();
  const step = gridStep(Math.max(e1 - e0, n1 - n0));
  const a = Math.floor(e0 / step) * step, b = Math.ceil(e1 / step) * step;
  const c = Math.floor(n0 / step) * step, d = Math.ceil(n1 / step) * step;
  const line = (pts, major) =>
    L.polyline(pts.map(proj.toLatLng), {
      color: major ? '#6b7280' : '#c7ccd4', weight: major ? 1.5 : 1, interactive: false,
    }).addTo(grid);
  const label = (p, text, cls) =>
    L.marker(proj.toLatLng(p), {
      icon: L.divIcon({ className: `grid-label ${cls}`, html: text, iconSize: null }),
      interactive: false, keyboard: false,
    }).addTo(grid);
  for (let e = a; e <= b; e += step) {
    line([[e, c], [e, d]], e === 0);
    label([e, c], `${e} m`, 'grid-e');
  }
  for (let n = c; n <= d; n += step) {
    line([[a, n], [b, n]], n === 0);
    label([a, n], `${n} m`, 'grid-n');
  }
  label([a, d], 'N ↑ · E →', 'grid-axes');
}

/** The scenario's extent [e0, n0, e1, n1] with a margin. */
export function extent(sc, more = []) {
  const pts = [sc.mission.start, sc.mission.end, ...sc.users.map((u) => u.position), ...sc.targets.map((t) => t.position), ...more];
  const es = pts.map((p) => p[0]), ns = pts.map((p) => p[1]);
  const m = Math.max(30, 0.1 * Math.max(Math.max(...es) - Math.min(...es), Math.max(...ns) - Math.min(...ns)));
  return [Math.min(...es) - m, Math.min(...ns) - m, Math.max(...es) + m, Math.max(...ns) + m];
}

/** Fits the map to an extent. */
export function fit(view, [e0, n0, e1, n1]) {
  view.map.fitBounds(L.latLngBounds(view.proj.toLatLng([e0, n0]), view.proj.toLatLng([e1, n1])), { padding: [10, 10] });
  view.scale();
}
