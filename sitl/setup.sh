#!/usr/bin/env bash
# Idempotent setup of the fake-autopilot virtualenv (sitl/.venv).
#
#   sitl/setup.sh            # creates/refreshes sitl/.venv, then
#   sitl/.venv/bin/python sitl/fake_autopilot.py --listen udpin:127.0.0.1:0 ...
#
# Only python3 (with its venv module) is assumed; packages come from PyPI.
# The venv is rebuilt when it is missing, broken, or requirements.txt changed
# (a sha256 stamp of requirements.txt is kept inside .venv). Exits non-zero on failure.
set -euo pipefail

HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
VENV="$HERE/.venv"
REQ="$HERE/requirements.txt"
STAMP="$VENV/.requirements.sha256"
PY="${PYTHON:-python3}"

if ! command -v "$PY" >/dev/null 2>&1; then
    echo "sitl/setup.sh: $PY not found" >&2
    exit 1
fi

# Serialise concurrent callers (e.g. parallel test binaries) when flock exists.
if command -v flock >/dev/null 2>&1 && [[ -z "${SITL_SETUP_LOCKED:-}" ]]; then
    export SITL_SETUP_LOCKED=1
    exec flock "$HERE/.setup.lock" bash "$0" "$@"
fi

want="$("$PY" -c 'import hashlib,sys; print(hashlib.sha256(open(sys.argv[1],"rb").read()).hexdigest())' "$REQ")"

if [[ -x "$VENV/bin/python" && -f "$STAMP" && "$(cat "$STAMP")" == "$want" ]] \
   && "$VENV/bin/python" -c 'import pymavlink.dialects.v20.ardupilotmega' >/dev/null 2>&1; then
    exit 0
fi

echo "sitl/setup.sh: creating virtualenv in $VENV" >&2
rm -rf "$VENV"
if ! "$PY" -m venv "$VENV"; then
    echo "sitl/setup.sh: '$PY -m venv' failed (Debian/Ubuntu: apt-get install python3-venv)" >&2
    rm -rf "$VENV"
    exit 1
fi
if ! "$VENV/bin/python" -m pip install --quiet --no-input --disable-pip-version-check -r "$REQ"; then
    echo "sitl/setup.sh: pip install -r $REQ failed" >&2
    rm -rf "$VENV"
    exit 1
fi
if ! "$VENV/bin/python" -c 'import pymavlink.dialects.v20.ardupilotmega'; then
    echo "sitl/setup.sh: pymavlink does not import" >&2
    rm -rf "$VENV"
    exit 1
fi
echo "$want" > "$STAMP"
echo "sitl/setup.sh: virtualenv ready" >&2
