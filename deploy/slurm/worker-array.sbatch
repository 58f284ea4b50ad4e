#!/usr/bin/env bash
# One smectite worker per array task. Submit with `smectite slurm submit`
# (which sizes the array from the campaign's queue) or by hand:
#
#   sbatch --array=0-7 --cpus-per-task=4 --time=04:00:00 deploy/slurm/worker-array.sbatch
#
# Settings, from the submitting environment (sbatch exports it):
#   SMECTITE_COORDINATOR      the coordinator URL (required), e.g. https://login2:8080
#   SMECTITE_CA_CERT          the CA that signed the coordinator's certificate
#                             (default $SMECTITE_CONFIG_DIR/ca.pem if it exists,
#                             where deploy/slurm/coordinator.sh makes it; the
#                             system's roots are trusted as well)
#   SMECTITE_WORKER_TOKEN     the worker-scope token, or instead
#   SMECTITE_WORKER_TOKEN_FILE  a file holding it, readable by you only
#                             (default $SMECTITE_CONFIG_DIR/worker-token, where
#                             SMECTITE_CONFIG_DIR defaults to ~/.config/smectite)
#   SMECTITE_BIN              the smectite binary (default: smectite in PATH)
#   SMECTITE_SLOTS            jobs run at once per task (default 1); each job
#                             gets SLURM_CPUS_PER_TASK / SMECTITE_SLOTS threads
#   SMECTITE_IDLE_TIMEOUT     seconds without work before the task ends (default 300)
#   SMECTITE_MAX_RUN_TIME     seconds before the worker stops taking work (optional)
#   SMECTITE_ALLOW_COMMAND    the programs `command` jobs may start, `:`-separated
#                             (optional; without it `command` jobs are refused)
#   SMECTITE_WORKER_ARGS      further `smectite worker` options, split on spaces
#                             (e.g. "--poll-interval 1 --on-sigterm finish")
#
# Slurm sends SIGTERM 5 minutes before the time limit (--signal below), and on
# preemption or scancel: the worker hands its leases back and the jobs run
# elsewhere; after a SIGKILL (node failure) the leases simply expire. Nothing
# is lost either way.
#
#SBATCH --job-name=smectite-worker
#SBATCH --cpus-per-task=1
#SBATCH --time=04:00:00
#SBATCH --output=smectite-worker-%A_%a.log
#SBATCH --signal=B:TERM@300
set -euo pipefail

die() {
    echo "smectite-worker: error: $*" >&2
    exit 1
}

[[ -n ${SMECTITE_COORDINATOR:-} ]] || die "SMECTITE_COORDINATOR is not set (expected the coordinator URL, e.g. https://login2:8080)"

if [[ -z ${SMECTITE_WORKER_TOKEN:-} ]]; then
    token_file=${SMECTITE_WORKER_TOKEN_FILE:-${SMECTITE_CONFIG_DIR:-$HOME/.config/smectite}/worker-token}
    [[ -r $token_file ]] || die "no SMECTITE_WORKER_TOKEN and token file $token_file is not readable"
    # The token grants job results: refuse a file others can read.
    mode=$(stat -c %a "$token_file")
    [[ $mode =~ ^[0-7]00$ ]] || die "token file $token_file has mode $mode, expected 600 or 400 (chmod 600 $token_file)"
    SMECTITE_WORKER_TOKEN=$(tr -d '[:space:]' <"$token_file")
    [[ -n $SMECTITE_WORKER_TOKEN ]] || die "token file $token_file is empty"
fi
# Passed through the environment, not argv, so `ps` does not show it.
export SMECTITE_WORKER_TOKEN

if [[ -z ${SMECTITE_CA_CERT:-} ]]; then
    ca=${SMECTITE_CONFIG_DIR:-$HOME/.config/smectite}/ca.pem
    [[ -s $ca ]] && export SMECTITE_CA_CERT=$ca
fi

cpus=${SLURM_CPUS_PER_TASK:-1}
slots=${SMECTITE_SLOTS:-1}
((slots >= 1 && slots <= cpus)) || die "SMECTITE_SLOTS=$slots, expected 1 to SLURM_CPUS_PER_TASK=$cpus"
threads=$((cpus / slots))
export RAYON_NUM_THREADS=$threads

extra=()
[[ -n ${SMECTITE_MAX_RUN_TIME:-} ]] && extra+=(--max-run-time "$SMECTITE_MAX_RUN_TIME")
read -r -a more <<<"${SMECTITE_WORKER_ARGS:-}"
extra+=("${more[@]}")

echo "smectite-worker: job ${SLURM_JOB_ID:-?} array ${SLURM_ARRAY_JOB_ID:-?}_${SLURM_ARRAY_TASK_ID:-?} on $(hostname): $slots slot(s) x $threads thread(s), coordinator $SMECTITE_COORDINATOR"

# exec: the worker itself receives Slurm's signals. It records SLURM_JOB_ID,
# SLURM_ARRAY_JOB_ID and SLURM_ARRAY_TASK_ID as its labels.
exec "${SMECTITE_BIN:-smectite}" worker \
    --coordinator "$SMECTITE_COORDINATOR" \
    --slots "$slots" \
    --threads-per-job "$threads" \
    --idle-timeout "${SMECTITE_IDLE_TIMEOUT:-300}" \
    "${extra[@]}"
