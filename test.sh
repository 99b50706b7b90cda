#!/usr/bin/env bash
# Run the whole test suite (unit + topic-level). Bootstraps the workspace first
# if needed. Extra arguments go to pytest, e.g. ./test.sh -m "not slow" -x
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
"$ROOT/ros2_ws/bootstrap.sh"
# shellcheck disable=SC1091
. "$ROOT/ros2_ws/env.sh"
cd "$ROOT"
exec python -m pytest "$@"
