#!/usr/bin/env bash
# Runs a node table script (scripts/results_tables.mjs, rotation_table.mjs) on a committed
# fixture results directory and compares its output with the committed expected table byte for
# byte; prints the difference when they differ. Skips (exit 77) when node is absent.
#   table_test.sh SCRIPT.mjs FIXTURE_DIR EXPECTED.md
set -euo pipefail
script="$1" fixture="$2" expected="$3"
if ! command -v node > /dev/null; then
  echo "SKIPPED: node is not installed (scripts/install-deps.sh installs it)"
  exit 77
fi
actual="$(mktemp)"
trap 'rm -f "$actual"' EXIT
node "$script" "$fixture" > "$actual"
if ! cmp -s "$expected" "$actual"; then
  echo "$script $fixture differs from $expected:"
  diff -u "$expected" "$actual" || true
  exit 1
fi
echo "$script $fixture: output identical to $expected"
