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
cargo test --release -p smectite --test dashboard_browser -- --ignored --nocapture
