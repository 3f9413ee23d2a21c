#!/usr/bin/env bash
# The page's browser tests (tests/browser/page.test.mjs, node:test +
# playwright-core): Debian's chromium (installed with apt when missing;
# playwright's own browser download is never used), `npm ci` in web/, the
# check that the committed web/vendor/leaflet equals the locked version's
# dist files, then the tests against the built target/debug/isac-planner
# (`serve --listen 127.0.0.1:0 --data TMP --vehicle fake=URL`) and the fake
# autopilot (sitl/.venv). Screenshots go to target/browser-test-output/.
# scripts/test.sh calls it after the cargo tests; alone it builds the binary
# when it is missing.
set -euo pipefail
cd "$(dirname "$0")/.."
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
if [ ! -x /usr/bin/chromium ]; then
    echo "installing chromium ..." >&2
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq chromium >/dev/null
fi
if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
    echo "browser-test: node and npm are needed (Node.js 20 or later)" >&2
    exit 1
fi
(cd web && npm ci --no-audit --no-fund --loglevel=error)
scripts/vendor-web.sh --check
[ -x target/debug/isac-planner ] || cargo build
sitl/setup.sh
export OPENBLAS_NUM_THREADS=1
rm -rf target/browser-test-output
node --test --test-reporter=spec tests/browser/page.test.mjs
echo "browser-test: screenshots in target/browser-test-output/"
