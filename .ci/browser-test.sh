#!/usr/bin/env bash
# The dashboard in a real headless Chromium: installs Debian's chromium and
# chromium-driver when missing (needs root), then runs the ignored browser
# test. Screenshots land in target/dashboard-screenshots/.
set -euo pipefail
cd "$(dirname "$0")/.."

if ! command -v chromium >/dev/null || ! command -v chromedriver >/dev/null; then
    export DEBIAN_FRONTEND=noninteractive
    apt-get update
    apt-get install -y chromium chromium-driver
fi
# --workspace, as the README's test command: the same features, so the test
# binary that command built is reused (`-p smectite` would rebuild the crate).
cargo test --workspace --release --test cli dashboard_browser -- --ignored --nocapture
