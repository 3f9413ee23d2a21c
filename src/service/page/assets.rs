//! The page's files, embedded in the binary at build time (so `cargo build`
//! needs no npm): the hand-written page of `web/page/` and the Leaflet dist
//! files `scripts/vendor-web.sh` copies from `web/node_modules` into
//! `web/vendor/leaflet/` (committed; `scripts/browser-test.sh` checks the
//! copy equals the locked version's).

/// One embedded file.
#[derive(Debug, Clone, Copy)]
pub struct Asset {
    /// Its path under `/page/`.
    pub path: &'static str,
    /// Its `Content-Type`.
    pub content_type: &'static str,
    /// Its bytes.
    pub bytes: &'static [u8],
}

const JS: &str = "text/javascript; charset=utf-8";
const CSS: &str = "text/css; charset=utf-8";

macro_rules! asset {
    ($path:literal, $ct:expr, $file:literal) => {
        Asset {
            path: $path,
            content_type: $ct,
            bytes: include_bytes!(concat!(env!("CARGO_MANIFEST_DIR"), "/web/", $file)),
        }
    };
}

/// The page's HTML (`GET /`); `__TILES__` is replaced with the tile
/// template (HTML-escaped, empty without `--tiles`).
pub const INDEX: &str = include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/web/page/index.html"));

/// Every file under `/page/`.
pub const ASSETS: &[Asset] = &[
    asset!("app.js", JS, "page/app.js"),
    asset!("api.js", JS, "page/api.js"),
    asset!("geo.js", JS, "page/geo.js"),
    asset!("map.js", JS, "page/map.js"),
    asset!("scenario.js", JS, "page/scenario.js"),
    asset!("planview.js", JS, "page/planview.js"),
    asset!("charts.js", JS, "page/charts.js"),
    asset!("job.js", JS, "page/job.js"),
    asset!("vehicle.js", JS, "page/vehicle.js"),
    asset!("style.css", CSS, "page/style.css"),
    asset!("icon.svg", "image/svg+xml", "page/icon.svg"),
    asset!("vendor/leaflet/leaflet.js", JS, "vendor/leaflet/leaflet.js"),
    asset!(
        "vendor/leaflet/leaflet.css",
        CSS,
        "vendor/leaflet/leaflet.css"
    ),
];

/// The file at `path` (under `/page/`), if embedded.
pub fn find(path: &str) -> Option<&'static Asset> {
    ASSETS.iter().find(|a| a.path == path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_asset_is_found_and_nothing_else() {
        for a in ASSETS {
            assert!(!a.bytes.is_empty(), "{} is empty", a.path);
            assert_eq!(find(a.path).map(|f| f.path), Some(a.path));
        }
        assert!(find("../Cargo.toml").is_none());
        assert!(find("").is_none());
        assert!(INDEX.contains("__TILES__"));
    }
}
