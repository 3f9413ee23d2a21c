#!/usr/bin/env bash
# Copies the Leaflet dist files the page uses from web/node_modules (the
# version web/package-lock.json locks) into web/vendor/leaflet/, which is
# committed: the binary embeds them (src/service/page/assets.rs), so a
# fresh clone builds without npm.
#   scripts/vendor-web.sh          copy (run `npm ci` in web/ first)
#   scripts/vendor-web.sh --check  exit 1 unless the committed copy equals
#                                  node_modules' (scripts/browser-test.sh)
set -euo pipefail
cd "$(dirname "$0")/../web"
src=node_modules/leaflet
dst=vendor/leaflet
files=(dist/leaflet.js dist/leaflet.css LICENSE)
[ -d "$src" ] || { echo "vendor-web: $src missing: run 'npm ci' in web/" >&2; exit 2; }
want=$(node -p "require('./package-lock.json').packages['node_modules/leaflet'].version")
have=$(node -p "require('./$src/package.json').version")
if [ "$want" != "$have" ]; then
    echo "vendor-web: node_modules has leaflet $have, the lock file $want: run 'npm ci'" >&2
    exit 2
fi
if [ "${1:-}" = "--check" ]; then
    for f in "${files[@]}"; do
        if ! cmp -s "$src/$f" "$dst/$(basename "$f")"; then
            echo "vendor-web: $dst/$(basename "$f") differs from leaflet $want's $f: run scripts/vendor-web.sh" >&2
            exit 1
        fi
    done
    echo "vendor-web: web/$dst equals leaflet $want"
    exit 0
fi
mkdir -p "$dst"
for f in "${files[@]}"; do
    cp "$src/$f" "$dst/$(basename "$f")"
done
echo "$want" > "$dst/VERSION"
echo "vendor-web: copied leaflet $want into web/$dst"
