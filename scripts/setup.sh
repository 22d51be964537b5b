#!/usr/bin/env bash
# Installs what mission control needs on a fresh Debian machine: `setup.sh run` what running
# it needs, `setup.sh test` (the default) that plus what the tests need. Idempotent: installs
# only what is missing. Later parts add theirs here (OpenCV, Mesa's CPU graphics drivers).
set -euo pipefail

MODE="${1:-test}"
case "$MODE" in
    run | test) ;;
    *) echo "setup: unknown mode '$MODE' (expected run or test)" >&2; exit 2 ;;
esac

# Running: the engine, simulator and server need no system library.
APT_PACKAGES=()
if [ "$MODE" = test ]; then
    # The browser test of the operator's page (tests/e2e/browser.rs) drives headless Chromium.
    APT_PACKAGES+=(chromium)
fi

missing=()
for pkg in ${APT_PACKAGES[@]+"${APT_PACKAGES[@]}"}; do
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
