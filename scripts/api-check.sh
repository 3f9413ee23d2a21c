#!/usr/bin/env bash
# schemathesis (from PyPI) against the service's /v1/openapi.json: starts
# `isac-planner serve` (the built debug binary) on 127.0.0.1 with a fresh
# data directory, one finished paper-fig3 job and one (unreachable)
# vehicle, and runs the coverage and fuzzing phases with a bounded number
# of examples, checking that no answer is a 5xx and that every answer fits
# the document. DELETE is left out (it would remove the job the other
# operations read), and so is the vehicle's event stream (it never ends by
# design; tests/it/serve.rs reads it). The virtualenv lives in target/schemathesis-venv
# (rebuilt when scripts/schemathesis-requirements.txt changes).
#
#   scripts/api-check.sh [BINARY]      # default target/debug/isac-planner
set -euo pipefail
cd "$(dirname "$0")/.."
BIN="${1:-target/debug/isac-planner}"
VENV=target/schemathesis-venv
REQ=scripts/schemathesis-requirements.txt
PY="${PYTHON:-python3}"

if ! [[ -x "$VENV/bin/st" ]] || ! cmp -s "$REQ" "$VENV/.requirements"; then
    rm -rf "$VENV"
    "$PY" -m venv "$VENV"
    "$VENV/bin/pip" install --quiet --no-input --disable-pip-version-check -r "$REQ"
    cp "$REQ" "$VENV/.requirements"
fi

DATA="$(mktemp -d)"
PID=""
cleanup() {
    if [[ -n "$PID" ]]; then kill "$PID" 2>/dev/null || true; wait "$PID" 2>/dev/null || true; fi
    rm -rf "$DATA"
}
trap cleanup EXIT
"$BIN" serve --listen 127.0.0.1:0 --data "$DATA/d" --workers 1 \
    --vehicle v1=udpout:127.0.0.1:9 >"$DATA/out" 2>"$DATA/err" &
PID=$!
for _ in $(seq 300); do
    grep -q '^LISTENING ' "$DATA/out" 2>/dev/null && break
    sleep 0.1
done
URL="$(sed -n 's/^LISTENING //p' "$DATA/out")"
[[ -n "$URL" ]] || { echo "api-check: serve did not start" >&2; cat "$DATA/err" >&2; exit 1; }
TOKEN="$(cat "$DATA/d/token")"

# One finished job, so that the plan's files answer 200 as well.
ID="$("$VENV/bin/python" - "$URL" "$TOKEN" <<'PY'
import json, sys, time, urllib.request
url, token = sys.argv[1], sys.argv[2]
h = {"Authorization": "Bearer " + token, "Content-Type": "application/json"}
body = json.dumps({"scenario_toml": open("missions/paper-fig3.toml").read(), "scheme": "heuristic"})
r = urllib.request.urlopen(urllib.request.Request(url + "/v1/plans", body.encode(), h))
job = json.load(r)["id"]
for _ in range(600):
    s = json.load(urllib.request.urlopen(urllib.request.Request(url + "/v1/plans/" + job, headers=h)))
    if s["state"] == "succeeded":
        print(job)
        sys.exit(0)
    if s["state"] not in ("queued", "running"):
        sys.exit("job ended " + s["state"])
    time.sleep(0.1)
sys.exit("job did not finish")
PY
)"

cat >"$DATA/schemathesis.toml" <<TOML
[parameters]
id = "$ID"
name = "v1"

[[operations]]
include-path = "/v1/plans/{id}/plots/{name}"
parameters = { name = "trajectory.svg" }
TOML

"$VENV/bin/st" --config-file "$DATA/schemathesis.toml" run "$URL/v1/openapi.json" \
    -H "Authorization: Bearer $TOKEN" \
    --checks not_a_server_error,response_schema_conformance \
    --exclude-method DELETE --exclude-path '/v1/vehicles/{name}/events' ${API_CHECK_ARGS:-} \
    --phases coverage,fuzzing \
    --max-examples "${API_CHECK_EXAMPLES:-10}" \
    --generation-deterministic \
    --request-timeout 20 \
    --no-color
