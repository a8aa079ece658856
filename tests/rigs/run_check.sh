#!/usr/bin/env bash
# ctest rigs.schema: rigs/*.json against rigs/rig.schema.json (check_rigs.mjs). Exit 77 with
# "SKIPPED: ..." when node or the pinned Ajv (npm ci here, scripts/install-deps.sh) is missing.
# usage: run_check.sh SOURCE_DIR
set -euo pipefail
here="$(dirname "$0")"
if ! command -v node >/dev/null; then
  echo "SKIPPED: node not found (Debian: apt-get install nodejs)"
  exit 77
fi
if [ ! -d "$here/node_modules/ajv" ]; then
  echo "SKIPPED: $here/node_modules/ajv missing (scripts/install-deps.sh runs npm ci there)"
  exit 77
fi
exec node "$here/check_rigs.mjs" "$1"
