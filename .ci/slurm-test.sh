#!/usr/bin/env bash
# Live Slurm test (issue 7): workers started by a real Slurm as a job array.
#
# Installs Debian's slurm-wlm and munge if missing, starts a single-node Slurm
# (deploy/slurm/single-node.sh, config written under a temp dir), the
# coordinator on 127.0.0.1 over HTTPS (deploy/slurm/coordinator.sh), then:
#   1. a synthetic campaign, workers from `smectite slurm submit`: it must
#      converge, every job done by a worker carrying Slurm labels, and the
#      array tasks must end by themselves (idle timeout);
#   2. a campaign of slow `command` jobs: one array task is cancelled with
#      scancel (SIGTERM: the worker hands its lease back, no failure counted)
#      and one worker is SIGKILLed (its lease must expire) while running jobs;
#      every job must still complete, on the remaining task.
# Every daemon it starts is stopped by pid on exit. Needs root (apt-get,
# slurmd). Exits non-zero with a message naming the failed check.
#
#   .ci/slurm-test.sh                 # builds the binary with cargo
#   SMECTITE_BIN=path .ci/slurm-test.sh
set -euo pipefail
cd "$(dirname "$0")/.."
repo=$(pwd)

log() { echo "slurm-test: $*"; }
fail() {
    echo "slurm-test: FAIL: $*" >&2
    exit 1
}

[[ $(id -u) -eq 0 ]] || fail "needs root: it installs packages and runs slurmd"

# --- packages -------------------------------------------------------------
missing=()
for tool in munged slurmctld slurmd sbatch scancel curl jq sqlite3 openssl; do
    command -v "$tool" >/dev/null || missing+=("$tool")
done
if ((${#missing[@]})); then
    log "installing slurm-wlm, munge, curl, jq, sqlite3, openssl (missing: ${missing[*]})"
    export DEBIAN_FRONTEND=noninteractive
    timeout 600 apt-get update -q >/dev/null || fail "apt-get update failed"
    timeout 900 apt-get install -y -q --no-install-recommends \
        slurm-wlm munge curl jq sqlite3 openssl ca-certificates >/dev/null ||
        fail "apt-get install slurm-wlm munge curl jq sqlite3 openssl failed"
fi

# --- the binary -------------------------------------------------------------
if [[ -z ${SMECTITE_BIN:-} ]]; then
    log "building smectite (release)"
    timeout 1800 cargo build --release -q -p smectite || fail "cargo build -p smectite failed"
    SMECTITE_BIN=${CARGO_TARGET_DIR:-target}/release/smectite
fi
SMECTITE_BIN=$(realpath "$SMECTITE_BIN")
[[ -x $SMECTITE_BIN ]] || fail "SMECTITE_BIN=$SMECTITE_BIN is not executable"
export SMECTITE_BIN

# --- scratch space and cleanup --------------------------------------------
work=$(mktemp -d /tmp/smectite-slurm-test.XXXXXX)
chmod 755 "$work"
export SMECTITE_CONFIG_DIR=$work/config SMECTITE_STATE_DIR=$work/state
# Where coordinator.sh writes the worker token; sbatch hands this to the tasks.
export SMECTITE_WORKER_TOKEN_FILE=$SMECTITE_CONFIG_DIR/worker-token
# Ask for work every second, not every 5 s, between the filter's iterations.
export SMECTITE_WORKER_ARGS="--poll-interval 1"
array_jobs=()
passed=0
cleanup() {
    set +e
    for job in "${array_jobs[@]}"; do
        scancel "$job" 2>/dev/null
    done
    "$repo/deploy/slurm/coordinator.sh" stop >/dev/null
    "$repo/deploy/slurm/single-node.sh" stop "$work/slurm"
    if ((passed)); then
        rm -rf "$work"
    else
        echo "slurm-test: logs kept in $work (state/coordinator.log, slurm/log/, logs/)" >&2
    fi
}
trap cleanup EXIT
# Interrupted (Ctrl-C, an outer timeout): still clean up.
trap 'fail "interrupted"' INT TERM

# A TCP port nothing listens on, from a range well above the usual services.
free_port() {
    local port
    for _ in $(seq 50); do
        port=$((20000 + RANDOM % 20000))
        if ! (: </dev/tcp/127.0.0.1/"$port") 2>/dev/null; then
            echo "$port"
            return
        fi
    done
    fail "no free TCP port found"
}

# Runs the command "$2..." every second until it succeeds, for at most $1 seconds.
wait_until() {
    local limit=$1 waited=0
    shift
    until "$@"; do
        ((waited < limit)) || return 1
        sleep 1
        waited=$((waited + 1))
    done
}

# --- Slurm and the coordinator --------------------------------------------
# Four CPUs declared even on two cores: the second campaign runs three sleeping
# workers at once.
SLURM_CTLD_PORT=$(free_port) SLURMD_PORT=$(free_port) SLURM_CPUS=4 \
    timeout 120 "$repo/deploy/slurm/single-node.sh" start "$work/slurm" ||
    fail "single-node Slurm did not start (logs in $work/slurm/log)"
export SLURM_CONF=$work/slurm/slurm.conf

port=$(free_port)
export SMECTITE_LISTEN=127.0.0.1:$port
export SMECTITE_COORDINATOR=https://127.0.0.1:$port
timeout 60 "$repo/deploy/slurm/coordinator.sh" start || fail "the coordinator did not start"
# HTTPS with the CA coordinator.sh made; the array tasks find it in SMECTITE_CONFIG_DIR.
export CURL_CA_BUNDLE=$SMECTITE_CONFIG_DIR/ca.pem
user_token=$(cat "$SMECTITE_CONFIG_DIR/user-token")
api=$SMECTITE_COORDINATOR/api/v1

# GET $1 (a path under /api/v1) with the user token.
get() {
    curl -fsS --max-time 10 -H "Authorization: Bearer $user_token" "$api$1"
}

# POSTs the JSON file $1 as a campaign; prints its id.
create_campaign() {
    curl -fsS --max-time 10 -H "Authorization: Bearer $user_token" \
        -H 'Content-Type: application/json' --data-binary "@$1" "$api/campaigns" |
        jq -er '.id'
}

campaign_status() {
    get "/campaigns/$1" | jq -r '.status'
}

campaign_stopped() {
    [[ $(campaign_status "$1") != running ]]
}

# Whether campaign $1 has at least $2 jobs leased.
leased_at_least() {
    [[ $(get "/campaigns/$1" | jq -r .jobs.leased) -ge $2 ]]
}

array_gone() {
    [[ -z $(squeue -h -j "$1" 2>/dev/null) ]]
}

# The oedometric target of shared/data/synthetic (σ in Pa, e), as JSON arrays.
target_x='[500000,537845.2931,578555.1186,622346.2947,669452.0506,720123.2688,774629.8211,833262.0064,896332.0961,964175.9979,1037155.044,1115657.918,1200102.72,1290939.198,1388651.143,1493758.962,1606822.453,1728443.787,1859270.71,2000000]'
target_y='[0.6341371284,0.6310569756,0.621926753,0.6139916918,0.6113280328,0.6023411575,0.591656083,0.5827051597,0.5684407883,0.5629617156,0.5548655849,0.5640976107,0.541775719,0.5366352819,0.5353971664,0.5208751156,0.5172786703,0.5032124688,0.5128743043,0.498531552]'

# --- 1. a synthetic campaign on a Slurm job array ------------------------
cat >"$work/synthetic.json" <<EOF
{
  "name": "slurm-test synthetic",
  "model": {"kind": "synthetic"},
  "parameters": [
    {"name": "k1", "lo": 100, "hi": 5000, "scale": "linear"},
    {"name": "mu", "lo": 0, "hi": 1, "scale": "linear"}
  ],
  "fixed": {"rk_c": 0.05, "rk_t": 0.4, "D_s": 4.0},
  "target": {"x": $target_x, "y": $target_y},
  "filter": {"samples_per_iteration": 16, "max_iterations": 12, "tolerance": 0.01},
  "seed": 7,
  "lease_seconds": 30
}
EOF
started=$SECONDS
c1=$(create_campaign "$work/synthetic.json") || fail "POST /campaigns (synthetic) was refused"
log "campaign $c1 (synthetic) created"

submit_out=$("$SMECTITE_BIN" slurm submit --campaign "$c1" --token-file "$SMECTITE_CONFIG_DIR/user-token" --slots 1 --max-tasks 4 \
    --idle-timeout 15 --log-dir "$work/logs") || fail "smectite slurm submit failed"
log "$submit_out"
array1=$(sed -n 's/^submitted array job \([0-9]*\):.*/\1/p' <<<"$submit_out")
[[ -n $array1 ]] || fail "smectite slurm submit printed no array job id"
array_jobs+=("$array1")

wait_until 180 campaign_stopped "$c1" ||
    fail "campaign $c1 still running after 180 s: $(get "/campaigns/$c1" | jq -c .jobs_total)"
status=$(campaign_status "$c1")
[[ $status == converged ]] || fail "campaign $c1 ended as $status, expected converged: $(get "/campaigns/$c1" | jq -r .stop_reason)"
log "campaign $c1 converged in $((SECONDS - started)) s: $(get "/campaigns/$c1" | jq -c '{iteration, jobs_total}')"
# The exact posterior of this two-parameter problem (uniform prior, known 1 %
# noise, the other parameters at their true values), from a 300 x 300 grid
# over k1 in [1000, 2000], mu in [0.15, 0.45] (more than 6 std each way):
# k1 1573 +- 67, mu 0.296 +- 0.021 (the noise pulls mu below its true 0.35).
# Each posterior mean must be within one exact std of the exact mean: a
# converged filter on 48 samples lands well inside, while curves scored
# against the wrong x or a filter stuck elsewhere do not.
posterior=$(get "/campaigns/$c1/posterior") || fail "GET /campaigns/$c1/posterior failed"
log "posterior: $(jq -c '{names, mean, std}' <<<"$posterior")"
jq -e '[.names, .mean] | transpose | map({(.[0]): .[1]}) | add
       | ((.k1 - 1573) | fabs) <= 67 and ((.mu - 0.296) | fabs) <= 0.021' <<<"$posterior" >/dev/null ||
    fail "campaign $c1: posterior mean not within one std of the exact posterior (k1 1573 +- 67, mu 0.296 +- 0.021)"

# Every job must be done, its accepted result posted by a worker that an
# array task of $2 started (the labels the worker registered with). The REST
# API does not say which worker ran a job, so this reads the database, which
# SQLite allows beside the running coordinator.
check_slurm_workers() {
    local campaign=$1 array=$2 bad
    bad=$(sqlite3 -readonly "$SMECTITE_STATE_DIR/smectite.db" "
        SELECT j.id || ':' || j.state || ':' || COALESCE(w.labels_json, 'no worker')
        FROM jobs j
        LEFT JOIN results r ON r.job_id = j.id AND r.accepted = 1
        LEFT JOIN workers w ON w.id = r.worker_id
        WHERE j.campaign_id = $campaign
          AND (j.state != 'done'
               OR json_extract(w.labels_json, '$.slurm_array_job_id') IS NOT '$array'
               OR json_extract(w.labels_json, '$.slurm_array_task_id') IS NULL
               OR json_extract(w.labels_json, '$.slurm_job_id') IS NULL);") ||
        fail "cannot read $SMECTITE_STATE_DIR/smectite.db"
    [[ -z $bad ]] || fail "campaign $campaign: job(s) not done by a task of array $array (id:state:labels): $bad"
    local total
    total=$(sqlite3 -readonly "$SMECTITE_STATE_DIR/smectite.db" \
        "SELECT COUNT(*) FROM jobs WHERE campaign_id = $campaign")
    ((total > 0)) || fail "campaign $campaign has no jobs"
    echo "$total"
}
jobs1=$(check_slurm_workers "$c1" "$array1")
log "all $jobs1 jobs of campaign $c1 were done by tasks of array $array1"

# With no work left the tasks end by themselves after the 15 s idle timeout.
wait_until 60 array_gone "$array1" ||
    fail "array $array1 still has tasks 60 s after convergence: $(squeue -h -j "$array1")"
log "array $array1 ended by itself"

# --- 2. scancel and SIGKILL array tasks mid-job --------------------------
# A model that takes 8 s: long enough to be caught running.
cat >"$work/slow-model.sh" <<'EOF'
#!/bin/sh
# slow-model.sh K1 OUT: sleeps, then writes a line e(σ) whose slope depends on k1.
sleep 8
awk -v k1="$1" 'BEGIN {
    print "sigma_zz_pa,e"
    for (i = 0; i < 5; i++) { s = 500000 + 375000 * i; printf "%.1f,%.6f\n", s, 0.65 - s / (k1 * 1000) }
}' >"$2"
EOF
chmod 755 "$work/slow-model.sh"
cat >"$work/slow.json" <<EOF
{
  "name": "slurm-test slow",
  "model": {"kind": "command", "program": "$work/slow-model.sh", "args": ["{k1}", "{out}"],
            "timeout_s": 60, "x_column": "sigma_zz_pa", "y_column": "e"},
  "parameters": [{"name": "k1", "lo": 5000, "hi": 20000, "scale": "linear"}],
  "target": {"x": [500000, 1250000, 2000000], "y": [0.6, 0.55, 0.5]},
  "filter": {"samples_per_iteration": 3, "max_iterations": 1},
  "seed": 11,
  "lease_seconds": 6
}
EOF
started=$SECONDS
# Workers start only the programs they are allowed (sbatch exports this).
export SMECTITE_ALLOW_COMMAND=$work/slow-model.sh
c2=$(create_campaign "$work/slow.json") || fail "POST /campaigns (command) was refused"
log "campaign $c2 (slow command) created"
submit_out=$("$SMECTITE_BIN" slurm submit --campaign "$c2" --token-file "$SMECTITE_CONFIG_DIR/user-token" --slots 1 --max-tasks 3 \
    --idle-timeout 30 --log-dir "$work/logs") || fail "smectite slurm submit failed"
array2=$(sed -n 's/^submitted array job \([0-9]*\):.*/\1/p' <<<"$submit_out")
[[ -n $array2 ]] || fail "smectite slurm submit printed no array job id"
array_jobs+=("$array2")

wait_until 60 leased_at_least "$c2" 3 ||
    fail "the three jobs of campaign $c2 were not all leased within 60 s: $(get "/campaigns/$c2" | jq -c .jobs)"
sleep 2
# scancel: Slurm sends SIGTERM to every process of the task, the worker and
# its model run alike; the worker must hand the lease back.
log "all three jobs running: scancel ${array2}_0, SIGKILL the worker of ${array2}_1"
scancel "${array2}_0" || fail "scancel ${array2}_0 failed"
# A node that dies says nothing: SIGKILL the worker process itself (scancel
# --signal=KILL would not do, Slurm turns it into an orderly cancel). Its
# lease must expire.
job1=$(squeue -h -j "${array2}_1" -o %A) || fail "squeue does not know ${array2}_1"
killed=
for pid in $(scontrol listpids "$job1" | awk 'NR > 1 {print $1}'); do
    if [[ $(readlink "/proc/$pid/exe" 2>/dev/null) == "$SMECTITE_BIN" ]]; then
        kill -9 "$pid" && killed=$pid
    fi
done
[[ -n $killed ]] || fail "no smectite worker process found in Slurm job $job1 (${array2}_1)"

wait_until 120 campaign_stopped "$c2" ||
    fail "campaign $c2 still running 120 s after the cancels: $(get "/campaigns/$c2" | jq -c .jobs)"
samples=$(get "/campaigns/$c2/iterations/0/samples")
not_done=$(jq -r '.[] | select(.state != "done") | .job_id' <<<"$samples")
[[ -z $not_done ]] || fail "campaign $c2: job(s) $not_done did not complete after the cancels"
rerun=$(jq '[.[] | select(.attempts >= 2)] | length' <<<"$samples")
expired=$(jq '[.[] | .lease_expiries] | add' <<<"$samples")
failures=$(jq '[.[] | .failures] | add' <<<"$samples")
((rerun >= 2)) || fail "campaign $c2: expected the two interrupted jobs to run again, $rerun job(s) had a second attempt"
((expired >= 1)) || fail "campaign $c2: expected the killed worker's lease to expire, none did"
((failures == 0)) || fail "campaign $c2: $failures simulation failure(s) counted; a scancel must hand the lease back, not fail the job: $(jq -c '[.[] | select(.failures > 0) | {job_id, last_error}]' <<<"$samples")"
check_slurm_workers "$c2" "$array2" >/dev/null
log "campaign $c2: every job completed in $((SECONDS - started)) s by a task of array $array2; $rerun re-run, $expired expired lease(s)"

passed=1
log "PASS in $SECONDS s"
