#!/usr/bin/env bash
# Installs what building and testing mission control needs on a fresh Debian machine.
# Idempotent: installs only what is missing. The engine and simulator need no system
# library; later parts add theirs here (OpenCV, Mesa's CPU graphics drivers, Chromium).
set -euo pipefail

APT_PACKAGES=(
    # The browser test of the operator's page (tests/e2e/browser.rs) drives headless Chromium.
    chromium
)

missing=()
for pkg in "${APT_PACKAGES[@]}"; do
    dpkg -s "$pkg" >/dev/null 2>&1 || missing+=("$pkg")
done
if [ "${#missing[@]}" -gt 0 ]; then
    if [ "$(id -u)" -ne 0 ]; then SUDO=sudo; else SUDO=; fi
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}"
fi

if ! command -v cargo >/dev/null 2>&1; then
    echo "setup: cargo not found; install the Rust toolchain (https://rustup.rs) first" >&2
    exit 1
fi
