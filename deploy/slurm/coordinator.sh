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
#   SMECTITE_URL         URL workers use (default https://<this host>:<port>)
#   SMECTITE_CONFIG_DIR  where the tokens live (default ~/.config/smectite):
#                        user-token and worker-token, created at first start
#                        with mode 600. A home directory shared with the
#                        compute nodes is how the array tasks find the token.
#   SMECTITE_TLS_CERT    the server's PEM certificate chain and key for HTTPS
#   SMECTITE_TLS_KEY     (default: tls/server.pem and tls/server.key in the
#                        config dir, made at first start with openssl and
#                        signed by a CA of their own, ca.pem beside the tokens;
#                        workers and `smectite slurm submit` trust that file).
#                        The made certificate names this host (hostname and
#                        hostname -f), localhost and 127.0.0.1, plus
#                        SMECTITE_TLS_SAN (e.g. "DNS:login2.cluster,IP:10.0.0.5").
#   SMECTITE_STATE_DIR   where smectite.db, coordinator.log and
#                        coordinator.pid live (default ~/.local/share/smectite).
#                        Keep the database on a local disk: SQLite over NFS
#                        is not safe.
set -euo pipefail

config_dir=${SMECTITE_CONFIG_DIR:-$HOME/.config/smectite}
state_dir=${SMECTITE_STATE_DIR:-$HOME/.local/share/smectite}
listen=${SMECTITE_LISTEN:-0.0.0.0:8080}
tls_cert=${SMECTITE_TLS_CERT:-$config_dir/tls/server.pem}
tls_key=${SMECTITE_TLS_KEY:-$config_dir/tls/server.key}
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

# A CA (ca.pem, its key ca.key) and a server certificate it signs, unless
# they exist: HTTPS with no certificate authority to ask.
ensure_certificate() {
    local tls_dir=$config_dir/tls
    [[ -s $tls_cert && -s $tls_key ]] && return 0
    [[ $tls_cert == "$tls_dir/server.pem" ]] || die "SMECTITE_TLS_CERT=$tls_cert does not exist"
    command -v openssl >/dev/null || die "openssl is needed to make a certificate (or set SMECTITE_TLS_CERT and SMECTITE_TLS_KEY)"
    mkdir -p "$tls_dir"
    chmod 700 "$tls_dir"
    local host fqdn san
    host=$(hostname)
    fqdn=$(hostname -f 2>/dev/null || echo "$host")
    san="DNS:$fqdn,DNS:$host,DNS:localhost,IP:127.0.0.1${SMECTITE_TLS_SAN:+,$SMECTITE_TLS_SAN}"
    (
        umask 077
        if [[ ! -s $config_dir/ca.key ]]; then
            openssl req -x509 -newkey ec -pkeyopt ec_paramgen_curve:P-256 -nodes -days 3650 \
                -subj "/CN=smectite coordinator CA ($fqdn)" \
                -addext basicConstraints=critical,CA:TRUE -addext keyUsage=critical,keyCertSign,cRLSign \
                -keyout "$config_dir/ca.key" -out "$config_dir/ca.pem" 2>/dev/null ||
                die "openssl could not make the CA"
            chmod 644 "$config_dir/ca.pem"
        fi
        openssl req -newkey ec -pkeyopt ec_paramgen_curve:P-256 -nodes \
            -subj "/CN=$fqdn" -keyout "$tls_key" -out "$tls_dir/server.csr" 2>/dev/null ||
            die "openssl could not make the server key"
        openssl x509 -req -in "$tls_dir/server.csr" -CA "$config_dir/ca.pem" -CAkey "$config_dir/ca.key" \
            -CAcreateserial -days 825 -out "$tls_cert" \
            -extfile <(printf 'subjectAltName=%s\nextendedKeyUsage=serverAuth\nbasicConstraints=CA:FALSE\n' "$san") 2>/dev/null ||
            die "openssl could not sign the server certificate"
        rm -f "$tls_dir/server.csr"
    )
    echo "coordinator: made a server certificate for $san, signed by $config_dir/ca.pem"
}

# curl's option to trust the CA that signed our certificate, if we made it
# (two words: curl takes no --cacert=FILE form).
ca_option() {
    [[ -s $config_dir/ca.pem ]] && echo "--cacert $config_dir/ca.pem"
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
    echo "https://$host:$(port)/healthz"
}

start() {
    if pid=$(running_pid); then
        die "already running as pid $pid (log $log_file)"
    fi
    mkdir -p "$config_dir" "$state_dir"
    chmod 700 "$config_dir"
    ensure_token "$config_dir/user-token"
    ensure_token "$config_dir/worker-token"
    ensure_certificate
    # Tokens reach the server through its environment, never its argv.
    SMECTITE_USER_TOKEN=$(cat "$config_dir/user-token") \
        SMECTITE_WORKER_TOKEN=$(cat "$config_dir/worker-token") \
        nohup "${SMECTITE_BIN:-smectite}" serve --db "$state_dir/smectite.db" --listen "$listen" \
        --tls-cert "$tls_cert" --tls-key "$tls_key" \
        >>"$log_file" 2>&1 </dev/null &
    echo $! >"$pid_file"
    local waited=0
    until curl -fsS $(ca_option) --max-time 2 "$(health_url)" >/dev/null 2>&1; do
        kill -0 "$(cat "$pid_file")" 2>/dev/null || die "the coordinator exited; see $log_file"
        ((waited < 30)) || die "no answer on $(health_url) after 30 s; see $log_file"
        sleep 1
        waited=$((waited + 1))
    done
    local url=${SMECTITE_URL:-https://$(hostname -f 2>/dev/null || hostname):$(port)}
    echo "coordinator running as pid $(cat "$pid_file"), log $log_file"
    echo "export SMECTITE_COORDINATOR=$url"
    [[ -s $config_dir/ca.pem ]] && echo "export SMECTITE_CA_CERT=$config_dir/ca.pem"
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
    curl -fsS $(ca_option) --max-time 5 "$(health_url)" || die "pid $pid does not answer on $(health_url)"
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
