#!/usr/bin/env bash
# Runs one check of check_package.mjs (ctest unity.package.*); exit 77 with "SKIPPED: ..." when
# node is missing (scripts/install-deps.sh installs it).
# usage: run_check.sh CHECK SOURCE_DIR WORK_DIR
set -euo pipefail
if ! command -v node >/dev/null; then
  echo "SKIPPED: node not found (Debian: apt-get install nodejs)"
  exit 77
fi
exec node "$(dirname "$0")/check_package.mjs" "$@"
