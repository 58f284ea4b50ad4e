#!/usr/bin/env bash
# The OpenAPI document against the live coordinator: schemathesis (PyPI) with
# all its checks, the user token on the user-scope routes, the worker token on
# the worker-scope routes and no token on the public ones. Exits non-zero on
# any failure. Bounded: at most ST_EXAMPLES cases per operation and
# ST_MAX_TIME seconds per scope (four scopes; about 3 minutes on 2 cores).
# One schemathesis worker: with two, its Python (3.11) raised internal errors.
# Worker routes after registration need a worker's secret beside the worker
# token: the script registers one worker with curl and sends its secret on the
# worker scope, so those routes are exercised past the 401.
# .ci/schemathesis.toml holds the one per-operation setting (POST campaigns:
# cross-field rules JSON Schema cannot state answer 422), with its reason.
set -euo pipefail
cd "$(dirname "$0")/.."

BIN="${SMECTITE_BIN:-${CARGO_TARGET_DIR:-target}/release/smectite}"
EXAMPLES="${ST_EXAMPLES:-30}"
MAX_TIME="${ST_MAX_TIME:-40}"
PORT="${ST_PORT:-18089}"
[ -x "$BIN" ] || { echo "$BIN not found: build it with cargo build --release -p smectite"; exit 1; }
command -v schemathesis >/dev/null || python3 -m pip install --quiet schemathesis
command -v schemathesis >/dev/null || { echo "schemathesis did not install"; exit 1; }

tmp="$(mktemp -d)"
server=""
cleanup() {
    [ -n "$server" ] && kill "$server" 2>/dev/null && wait "$server" 2>/dev/null
    rm -rf "$tmp"
}
trap cleanup EXIT

user="st-user-$RANDOM$RANDOM"
worker="st-worker-$RANDOM$RANDOM"
SMECTITE_USER_TOKEN="$user" SMECTITE_WORKER_TOKEN="$worker" \
    "$BIN" serve --db "$tmp/st.db" --listen "127.0.0.1:$PORT" >"$tmp/serve.log" 2>&1 &
server=$!
base="http://127.0.0.1:$PORT"
for _ in $(seq 100); do
    curl -fsS "$base/healthz" >/dev/null 2>&1 && break
    sleep 0.1
done
curl -fsS "$base/healthz" >/dev/null || { cat "$tmp/serve.log"; exit 1; }

registered="$(curl -fsS -X POST "$base/api/v1/workers" \
    -H "Authorization: Bearer $worker" -H 'Content-Type: application/json' \
    -d '{"name": "schemathesis", "host": "localhost", "slots": 1}')"
secret="$(printf '%s' "$registered" | python3 -c 'import json, sys; print(json.load(sys.stdin)["worker_secret"])')"

config="$PWD/.ci/schemathesis.toml"
status=0
scope() { # scope TAG [TOKEN [HEADER...]]
    local tag="$1" token="${2:-}" auth=()
    [ -n "$token" ] && auth=(--header "Authorization: Bearer $token")
    shift $(($# < 2 ? $# : 2))
    for h in "$@"; do auth+=(--header "$h"); done
    echo "== schemathesis: tag $tag"
    # From the temporary folder: schemathesis keeps a cache in its working directory.
    (cd "$tmp" && schemathesis --config-file "$config" run "$base/api/openapi.json" --url "$base" --checks all \
        --include-tag "$tag" "${auth[@]}" --max-examples "$EXAMPLES" \
        --max-time "$MAX_TIME" --seed 1 --workers 1 --no-color \
        --report-dir "$tmp/report-$tag") || status=1
}
scope campaigns "$user"
scope reads "$user"
scope workers "$worker" "X-Smectite-Worker-Secret: $secret"
scope ops
if [ "$status" -ne 0 ]; then
    echo "schemathesis reported failures; the server log:"
    tail -n 50 "$tmp/serve.log"
fi
exit "$status"
