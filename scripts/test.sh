#!/usr/bin/env bash
# The one test command: installs what the tests need, then builds once (release, one target
# directory) and runs every test. `.ci/run` calls this.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh test
cargo test --release --workspace --locked
