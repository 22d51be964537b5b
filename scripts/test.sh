#!/usr/bin/env bash
# The one test command: installs what the tests need, then builds once (release, one target
# directory) and runs every test. `.ci/run` calls this.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh test
# Mesa's Vulkan device-select layer looks for a display and prints errors without one; the
# renderer's tests draw off-screen (mission-control sets the same for itself).
export NODEVICE_SELECT="${NODEVICE_SELECT:-1}"
cargo test --release --workspace --locked
# The real-time robot test whose OpenCV recogniser needs the CPU to itself (tests/e2e/robot.rs).
# --workspace keeps the features of the run above: no rebuild.
cargo test --release --workspace --locked --test e2e -- --ignored robot::a_pioneer
