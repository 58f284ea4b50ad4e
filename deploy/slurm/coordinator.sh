#!/usr/bin/env bash
# The smectite coordinator on a login or service node of a cluster.
#
#   deploy/slurm/coordinator.sh start    # background, prints the worker URL
#   deploy/slurm/coordinator.sh status   # asks /healthz
#   deploy/slurm/coordinator.sh stop     # SIGTERM by pid, SIGKILL after 30 s
#
# Settings (environment):
#   SMECTITE_BIN         the smectite binary (default: smectite in PATH)
#   SMECTITE_LISTEN      address to bind (default 0.0.0.0:8080)
#   SMECTITE_URL         URL workers use (default http://<this host>:<port>)
#   SMECTITE_CONFIG_DIR  where the tokens live (default ~/.config/smectite):
#                        user-token and worker-token, created at first start
#                        with mode 600. A home directory shared with the
#                        compute nodes is how the array tasks find the token.
#   SMECTITE_STATE_DIR   where smectite.db, coordinator.log and
#                        coordinator.pid live (default ~/.local/share/smectite).
#                        Keep the database on a local disk: SQLite over NFS
#                        is not safe.
set -euo pipefail

config_dir=${SMECTITE_CONFIG_DIR:-$HOME/.config/smectite}
state_dir=${SMECTITE_STATE_DIR:-$HOME/.local/share/smectite}
listen=${SMECTITE_LISTEN:-0.0.0.0:8080}
pid_file=$state_dir/coordinator.pid
log_file=$state_dir/coordinator.log

die() {
    echo "coordinator: error: $*" >&2
    exit 1
}

# The file $1 holding a token, created with a random one if it does not exist.
ensure_token() {
    local file=$1
    if [[ ! -s $file ]]; then
        (umask 077 && head -c 32 /dev/urandom | od -An -tx1 | tr -d ' \n' >"$file")
    fi
    local mode
    mode=$(stat -c %a "$file")
    [[ $mode =~ ^[0-7]00$ ]] || die "token file $file has mode $mode, expected 600 (chmod 600 $file)"
}

running_pid() {
    [[ -s $pid_file ]] && kill -0 "$(cat "$pid_file")" 2>/dev/null && cat "$pid_file"
}

port() {
    echo "${listen##*:}"
}

health_url() {
    local host=${listen%:*}
    [[ $host == 0.0.0.0 || $host == "[::]" ]] && host=127.0.0.1
    echo "http://$host:$(port)/healthz"
}

start() {
    if pid=$(running_pid); then
        die "already running as pid $pid (log $log_file)"
    fi
    mkdir -p "$config_dir" "$state_dir"
    chmod 700 "$config_dir"
    ensure_token "$config_dir/user-token"
    ensure_token "$config_dir/worker-token"
    # Tokens reach the server through its environment, never its argv.
    SMECTITE_USER_TOKEN=$(cat "$config_dir/user-token") \
        SMECTITE_WORKER_TOKEN=$(cat "$config_dir/worker-token") \
        nohup "${SMECTITE_BIN:-smectite}" serve --db "$state_dir/smectite.db" --listen "$listen" \
        >>"$log_file" 2>&1 </dev/null &
    echo $! >"$pid_file"
    local waited=0
    until curl -fsS --max-time 2 "$(health_url)" >/dev/null 2>&1; do
        kill -0 "$(cat "$pid_file")" 2>/dev/null || die "the coordinator exited; see $log_file"
        ((waited < 30)) || die "no answer on $(health_url) after 30 s; see $log_file"
        sleep 1
        waited=$((waited + 1))
    done
    local url=${SMECTITE_URL:-http://$(hostname -f 2>/dev/null || hostname):$(port)}
    echo "coordinator running as pid $(cat "$pid_file"), log $log_file"
    echo "export SMECTITE_COORDINATOR=$url"
}

stop() {
    local pid
    pid=$(running_pid) || {
        echo "coordinator: not running"
        return 0
    }
    kill "$pid"
    for _ in $(seq 30); do
        kill -0 "$pid" 2>/dev/null || break
        sleep 1
    done
    kill -0 "$pid" 2>/dev/null && kill -9 "$pid"
    rm -f "$pid_file"
    echo "coordinator stopped"
}

status() {
    local pid
    pid=$(running_pid) || die "not running"
    curl -fsS --max-time 5 "$(health_url)" || die "pid $pid does not answer on $(health_url)"
    echo
}

case ${1:-} in
start) start ;;
stop) stop ;;
status) status ;;
*)
    echo "usage: $0 start|stop|status" >&2
    exit 2
    ;;
esac
