// WGS84 <-> the scenario's local East/North frame, as src/mission/geodesy.rs
// computes it (map_3d's ENU on the tangent plane at the origin): the page
// places the vehicle's GLOBAL_POSITION_INT on the metre grid, and, with
// --tiles, the plan on the tile map.

const A = 6378137.0;
const F = 1 / 298.257223563;
const E2 = F * (2 - F);
const rad = (d) => (d * Math.PI) / 180;
const deg = (r) => (r * 180) / Math.PI;

function ecef(lat, lon, h) {
  const n = A / Math.sqrt(1 - E2 * Math.sin(lat) ** 2);
  return [
    (n + h) * Math.cos(lat) * Math.cos(lon),
    (n + h) * Math.cos(lat) * Math.sin(lon),
    (n * (1 - E2) + h) * Math.sin(lat),
  ];
}

function geodetic(x, y, z) {
  const lon = Math.atan2(y, x);
  const p = Math.hypot(x, y);
  let lat = Math.atan2(z, p * (1 - E2));
  let h = 0;
  for (let i = 0; i < 8; i++) {
    const n = A / Math.sqrt(1 - E2 * Math.sin(lat) ** 2);
    h = p / Math.cos(lat) - n;
    lat = Math.atan2(z, p * (1 - (E2 * n) / (n + h)));
  }
  return [lat, lon, h];
}

/** [east, north] metres of (lat, lon) degrees at altitude h (m above the origin's). */
export function toEnu(origin, latDeg, lonDeg, hAbove = 0) {
  const lat0 = rad(origin.lat_deg);
  const lon0 = rad(origin.lon_deg);
  const [x0, y0, z0] = ecef(lat0, lon0, origin.alt_amsl_m);
  const [x, y, z] = ecef(rad(latDeg), rad(lonDeg), origin.alt_amsl_m + hAbove);
  const dx = x - x0, dy = y - y0, dz = z - z0;
  const east = -Math.sin(lon0) * dx + Math.cos(lon0) * dy;
  const north =
    -Math.sin(lat0) * Math.cos(lon0) * dx - Math.sin(lat0) * Math.sin(lon0) * dy + Math.cos(lat0) * dz;
  return [east, north];
}

/** [lat, lon] degrees of the point (east, north) on the origin's tangent plane. */
export function toWgs84(origin, east, north) {
  const lat0 = rad(origin.lat_deg);
  const lon0 = rad(origin.lon_deg);
  const [x0, y0, z0] = ecef(lat0, lon0, origin.alt_amsl_m);
  const x = x0 - Math.sin(lon0) * east - Math.sin(lat0) * Math.cos(lon0) * north;
  const y = y0 + Math.cos(lon0) * east - Math.sin(lat0) * Math.sin(lon0) * north;
  const z = z0 + Math.cos(lat0) * north;
  const [lat, lon] = geodetic(x, y, z);
  return [deg(lat), deg(lon)];
}
