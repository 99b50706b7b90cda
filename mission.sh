#!/usr/bin/env bash
# Run a mission (default: the shipped default_mission scenario), record it to
# bags/ and print a summary. Bootstraps the workspace first if needed.
#   ./mission.sh                       # default mission
#   ./mission.sh walls_30x20 --seed 3  # any msl-mission arguments
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
"$ROOT/ros2_ws/bootstrap.sh"
# shellcheck disable=SC1091
. "$ROOT/ros2_ws/env.sh"
exec msl-mission "$@"
