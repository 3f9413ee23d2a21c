//! Local East/North metres ↔ WGS84 latitude/longitude around a plan's origin.
//!
//! The local frame is the East-North-Up tangent plane of the WGS84 ellipsoid at
//! the origin (`lat_deg`, `lon_deg`, height `alt_amsl_m`), computed with the
//! `map_3d` crate (geodetic ↔ ECEF ↔ ENU on the ellipsoid, not a flat-earth
//! approximation):
//!
//! - [`enu_to_wgs84`] maps the plane point (east, north, up = 0) to geodetic
//!   coordinates and keeps latitude/longitude (the mission flies at a height
//!   relative to home, so the point's geodetic height is not used);
//! - [`wgs84_to_enu`] is its exact inverse: it finds the geodetic height at
//!   which (lat, lon) lies on the plane and returns that point's east/north.
//!   Telemetry converted with it lands in the same frame as the plan, whatever
//!   altitude the vehicle reports.
//!
//! `alt_amsl_m` is used as the ellipsoidal height of the plane's anchor (the
//! geoid undulation is ignored). That changes the plane's horizontal scale by
//! about N/R ≈ 10⁻⁵ (under 5 cm over 5 km) but not the round trip, which is
//! exact to floating point.
//!
//! Quantisation: MAVLink carries latitude/longitude as degE7 integers. One
//! degE7 step is 1.11 cm of latitude (and 1.11 cm × cos(lat) of longitude), so
//! rounding moves a point by at most half a step per axis: ≤ 0.56 cm north,
//! ≤ 0.79 cm in all (at the equator). The unit tests check the float round trip
//! within 1 cm (it is ~1e-9 m) and the degE7 round trip within 1.2 cm.

use map_3d::Ellipsoid;

use super::error::MissionError;
use crate::scenario::Origin;

/// The farthest a plan position may be from its origin. ISAC missions span a
/// few kilometres; at 50 km the tangent plane misstates ground distances by
/// about a metre (e³/3R²), and beyond it a local frame is the wrong tool.
pub const MAX_LOCAL_RANGE_M: f64 = 50_000.0;

/// Checks that an origin can anchor a local frame: finite numbers, latitude in
/// [−90, 90], longitude in [−180, 180].
pub fn validate_origin(origin: &Origin) -> Result<(), MissionError> {
    let Origin {
        lat_deg,
        lon_deg,
        alt_amsl_m,
    } = *origin;
    if !lat_deg.is_finite() || !(-90.0..=90.0).contains(&lat_deg) {
        return Err(MissionError::BadOrigin(format!(
            "latitude {lat_deg} deg is not in [-90, 90]"
        )));
    }
    if !lon_deg.is_finite() || !(-180.0..=180.0).contains(&lon_deg) {
        return Err(MissionError::BadOrigin(format!(
            "longitude {lon_deg} deg is not in [-180, 180]"
        )));
    }
    if !alt_amsl_m.is_finite() {
        return Err(MissionError::BadOrigin(format!(
            "alt_amsl_m {alt_amsl_m} is not a finite number"
        )));
    }
    Ok(())
}

fn anchor(origin: &Origin) -> (f64, f64, f64) {
    (
        origin.lat_deg.to_radians(),
        origin.lon_deg.to_radians(),
        origin.alt_amsl_m,
    )
}

/// Local (east, north) metres → (latitude, longitude) in degrees.
///
/// The origin is not validated here (see [`validate_origin`]); non-finite
/// input gives non-finite output.
pub fn enu_to_wgs84(origin: &Origin, east: f64, north: f64) -> (f64, f64) {
    let (lat0, lon0, h0) = anchor(origin);
    let (lat, lon, _h) = map_3d::enu2geodetic(east, north, 0.0, lat0, lon0, h0, Ellipsoid::WGS84);
    (lat.to_degrees(), lon.to_degrees())
}

/// (latitude, longitude) in degrees → local (east, north) metres: the exact
/// inverse of [`enu_to_wgs84`] (see the module documentation).
pub fn wgs84_to_enu(origin: &Origin, lat_deg: f64, lon_deg: f64) -> (f64, f64) {
    let (lat0, lon0, h0) = anchor(origin);
    let (lat, lon) = (lat_deg.to_radians(), lon_deg.to_radians());
    // Find the geodetic height h at which (lat, lon, h) lies on the plane
    // (up = 0). d(up)/dh is the cosine of the angle between the two normals,
    // ≈ 1 near the origin, so a few Newton steps converge to well below a µm.
    let mut h = h0;
    let mut enu = (f64::NAN, f64::NAN, f64::NAN);
    for _ in 0..8 {
        let (x, y, z) = map_3d::geodetic2ecef(lat, lon, h, Ellipsoid::WGS84);
        enu = map_3d::ecef2enu(x, y, z, lat0, lon0, h0, Ellipsoid::WGS84);
        if !enu.2.is_finite() || enu.2.abs() < 1e-9 {
            break;
        }
        h -= enu.2;
    }
    (enu.0, enu.1)
}

/// Local (east, north) metres → (latitude, longitude, up) where `up` is the
/// height of the point above the local plane: [`wgs84_to_enu`] for a 3-D fix
/// (e.g. telemetry with its AMSL altitude). `up` ≈ altitude above home minus
/// the ellipsoid's drop below the plane (d²/2R, 2 m at 5 km).
pub fn wgs84_to_enu_up(origin: &Origin, lat_deg: f64, lon_deg: f64, alt_amsl_m: f64) -> f64 {
    let (lat0, lon0, h0) = anchor(origin);
    let (x, y, z) = map_3d::geodetic2ecef(
        lat_deg.to_radians(),
        lon_deg.to_radians(),
        alt_amsl_m,
        Ellipsoid::WGS84,
    );
    map_3d::ecef2enu(x, y, z, lat0, lon0, h0, Ellipsoid::WGS84).2
}

/// Degrees → degE7, rounded to the nearest integer. `None` when not finite or
/// outside the i32 range.
pub fn deg_to_e7(deg: f64) -> Option<i32> {
    let v = (deg * 1e7).round();
    if v.is_finite() && v >= i32::MIN as f64 && v <= i32::MAX as f64 {
        Some(v as i32)
    } else {
        None
    }
}

/// degE7 → degrees.
pub fn e7_to_deg(e7: i32) -> f64 {
    e7 as f64 / 1e7
}

/// Local (east, north) → (latitude degE7, longitude degE7), checked: the
/// position must be finite, within [`MAX_LOCAL_RANGE_M`] of the origin, and map
/// to a latitude in [−90, 90] and a longitude in [−180, 180] that maps back
/// within 1 cm. The error message completes "position (e, n) m …".
pub fn local_to_e7(origin: &Origin, east: f64, north: f64) -> Result<(i32, i32), String> {
    if !east.is_finite() || !north.is_finite() {
        return Err("is not finite".to_string());
    }
    let range = east.hypot(north);
    if range > MAX_LOCAL_RANGE_M {
        return Err(format!(
            "is {range:.0} m from the origin, more than the {MAX_LOCAL_RANGE_M:.0} m a local \
             tangent-plane frame is used for"
        ));
    }
    let (lat, lon) = enu_to_wgs84(origin, east, north);
    if !lat.is_finite()
        || !lon.is_finite()
        || !(-90.0..=90.0).contains(&lat)
        || !(-180.0..=180.0).contains(&lon)
    {
        return Err(format!(
            "maps to latitude {lat} deg, longitude {lon} deg, outside the valid range"
        ));
    }
    let (e2, n2) = wgs84_to_enu(origin, lat, lon);
    let err = (e2 - east).hypot(n2 - north);
    if !err.is_finite() || err > 0.01 {
        return Err(format!(
            "does not map back onto itself (error {err} m): too close to a pole?"
        ));
    }
    match (deg_to_e7(lat), deg_to_e7(lon)) {
        (Some(x), Some(y)) => Ok((x, y)),
        _ => Err(format!(
            "maps to latitude {lat} deg, longitude {lon} deg, which degE7 cannot carry"
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn origin() -> Origin {
        Origin {
            lat_deg: 49.5730,
            lon_deg: 11.0270,
            alt_amsl_m: 280.0,
        }
    }

    /// Every 500 m over a 5 km square centred on the origin (and one anchored
    /// at it), float round trip < 1 cm (it is ~nm) and degE7 round trip < 1.2 cm.
    #[test]
    fn round_trip_5km_square() {
        for o in [
            origin(),
            Origin {
                lat_deg: 0.0,
                lon_deg: 179.99,
                alt_amsl_m: 0.0,
            },
            Origin {
                lat_deg: -78.0,
                lon_deg: -45.0,
                alt_amsl_m: 1500.0,
            },
        ] {
            let mut worst_f = 0.0f64;
            let mut worst_q = 0.0f64;
            for i in -10..=10 {
                for j in -10..=10 {
                    let (e, n) = (i as f64 * 500.0, j as f64 * 500.0);
                    let (lat, lon) = enu_to_wgs84(&o, e, n);
                    let (e2, n2) = wgs84_to_enu(&o, lat, lon);
                    worst_f = worst_f.max((e2 - e).hypot(n2 - n));
                    let (x, y) = local_to_e7(&o, e, n).unwrap();
                    let (e3, n3) = wgs84_to_enu(&o, e7_to_deg(x), e7_to_deg(y));
                    worst_q = worst_q.max((e3 - e).hypot(n3 - n));
                }
            }
            assert!(worst_f < 0.01, "float round trip {worst_f} m at {o:?}");
            assert!(
                worst_f < 1e-6,
                "float round trip should be ~exact: {worst_f} m"
            );
            assert!(worst_q < 0.012, "degE7 round trip {worst_q} m at {o:?}");
        }
    }

    /// The mapping is a real ellipsoidal one: 1 km north is ~0.008987 deg of
    /// latitude at 49.57° N (meridian radius of curvature), not R = 6371 km's.
    #[test]
    fn uses_the_ellipsoid() {
        let o = origin();
        let (lat, lon) = enu_to_wgs84(&o, 0.0, 1000.0);
        assert!((lon - o.lon_deg).abs() < 1e-12);
        // meridian radius M = a(1−e²)/(1−e² sin²φ)^{3/2} at 49.573°
        let a = 6378137.0f64;
        let f = 1.0 / 298.257223563;
        let e2 = f * (2.0 - f);
        let s = o.lat_deg.to_radians().sin();
        let m = a * (1.0 - e2) / (1.0 - e2 * s * s).powf(1.5) + o.alt_amsl_m;
        let expect = (1000.0 / m).to_degrees();
        assert!(
            ((lat - o.lat_deg) - expect).abs() < 1e-8,
            "{} vs {}",
            lat - o.lat_deg,
            expect
        );
        // The origin maps onto itself.
        let (lat0, lon0) = enu_to_wgs84(&o, 0.0, 0.0);
        assert!((lat0 - o.lat_deg).abs() < 1e-12 && (lon0 - o.lon_deg).abs() < 1e-12);
    }

    #[test]
    fn deg_e7_rounding() {
        assert_eq!(deg_to_e7(49.57300004), Some(495_730_000));
        assert_eq!(deg_to_e7(49.57300006), Some(495_730_001));
        assert_eq!(deg_to_e7(-11.02700006), Some(-110_270_001));
        assert_eq!(deg_to_e7(f64::NAN), None);
        assert_eq!(deg_to_e7(300.0), None);
    }

    #[test]
    fn origin_validation() {
        assert!(validate_origin(&origin()).is_ok());
        for (lat, lon, alt) in [
            (90.5, 0.0, 0.0),
            (-91.0, 0.0, 0.0),
            (f64::NAN, 0.0, 0.0),
            (0.0, 180.1, 0.0),
            (0.0, f64::INFINITY, 0.0),
            (0.0, 0.0, f64::NAN),
        ] {
            let o = Origin {
                lat_deg: lat,
                lon_deg: lon,
                alt_amsl_m: alt,
            };
            assert!(
                matches!(validate_origin(&o), Err(MissionError::BadOrigin(_))),
                "{o:?}"
            );
        }
    }

    #[test]
    fn positions_out_of_range() {
        let o = origin();
        assert!(local_to_e7(&o, 60_000.0, 0.0).is_err());
        assert!(local_to_e7(&o, f64::NAN, 0.0).is_err());
        assert!(local_to_e7(&o, 49_000.0, 0.0).is_ok());
    }

    #[test]
    fn up_of_a_fix_above_home() {
        let o = origin();
        let (lat, lon) = enu_to_wgs84(&o, 0.0, 0.0);
        let up = wgs84_to_enu_up(&o, lat, lon, o.alt_amsl_m + 40.0);
        assert!((up - 40.0).abs() < 1e-6);
    }
}
