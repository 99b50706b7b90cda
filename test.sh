#!/usr/bin/env bash
# Run the whole test suite (unit + topic-level). Bootstraps the workspace first
# if needed. Extra arguments go to pytest, e.g. ./test.sh -m "not slow" -x
#
# Tests run in parallel (pytest-xdist) on up to 4 workers, one per core, by
# default: every topic test claims its own ROS domain id, so concurrent tests
# never share a graph. MSL_TEST_WORKERS=1 (or passing -n yourself, e.g. -n 0
# to debug with -s) overrides it.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
"$ROOT/ros2_ws/bootstrap.sh"
# shellcheck disable=SC1091
. "$ROOT/ros2_ws/env.sh"
cd "$ROOT"
cores=$(nproc 2>/dev/null || echo 1)
workers="${MSL_TEST_WORKERS:-$(( cores < 4 ? cores : 4 ))}"
parallel=()
if [[ "$workers" -gt 1 ]]; then
  # loadgroup: the whole-mission modules (xdist_group "missions", tests/conftest.py) run
  # on one worker one after the other; everything else is shared as it comes
  parallel=(-n "$workers" --dist loadgroup)
  for a in "$@"; do
    case "$a" in
      -n|-n*|--numprocesses*|no:xdist|-pno:xdist) parallel=() ;;
    esac
  done
fi
exec python -m pytest "${parallel[@]}" "$@"
