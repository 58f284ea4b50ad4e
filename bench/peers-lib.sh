# Shared by the peer scripts (source it): where things are, and the peers
# from Debian's packages when missing.
#
# Sets ROOT (the repository) and SHARED (the peers' benchmark folder,
# ../shared/bench/dem-peers beside the repository unless SHARED is set).
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
SHARED="${SHARED:-$ROOT/../shared/bench/dem-peers}"
if [ ! -d "$SHARED" ]; then
    echo "peers: no benchmark folder at $SHARED (set SHARED=...)" >&2
    exit 1
fi

# peers_install EXE:PACKAGE ...: installs each PACKAGE whose EXE is not on PATH.
peers_install() {
    local missing=() pair
    for pair in "$@"; do
        command -v "${pair%%:*}" >/dev/null || missing+=("${pair#*:}")
    done
    [ ${#missing[@]} -eq 0 ] && return 0
    apt-get update
    apt-cache policy "${missing[@]}"
    DEBIAN_FRONTEND=noninteractive apt-get install -y "${missing[@]}"
}

# peers_launch NP: the launcher prefix for NP MPI ranks (none for one).
peers_launch() {
    if [ "$1" -gt 1 ]; then
        echo "mpirun --allow-run-as-root --bind-to core -np $1"
    fi
}
