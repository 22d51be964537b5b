#!/usr/bin/env bash
# The main job: installs what is missing, builds in release, and runs mission-control
# (with no arguments: the server on http://127.0.0.1:8080 with the pacom mission running; open
# the printed address in a browser). Arguments go to mission-control.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh run
exec cargo run --quiet --release --locked -p server --bin mission-control -- "$@"
