#!/usr/bin/env bash
# Writes OUT_DIR/com.handretarget-<version>.tgz (OUT_DIR defaults to dist/): the Unity package
# apps/unity in npm pack's layout, every file under a package/ folder, which is what Unity's
# Package Manager installs with "Add package from tarball...". Every file of the folder, .meta
# files and the ~ folders (Samples~, Documentation~) included, dot files excluded. The entries
# are sorted, owned by 0:0 and dated at the last commit (or 0 outside git), and gzip stores no
# name or time, so the same sources give the same bytes. Refuses if a .meta is missing or
# orphaned (scripts/unity-metas.mjs --check): Unity ignores a file without one in a tarball
# package. The tarball is written to a temporary name and renamed, so an interrupted run leaves
# any previous one intact.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out=${1:-$root/dist}
pkg="$root/apps/unity"
version=$(sed -n 's/^ *"version": *"\([^"]*\)".*/\1/p' "$pkg/package.json" | head -1)
[ -n "$version" ] || { echo "error: $pkg/package.json: no \"version\"" >&2; exit 1; }
node "$root/scripts/unity-metas.mjs" --check "$pkg" >/dev/null || {
  echo "error: the package's .meta files are not complete (above); run: node scripts/unity-metas.mjs" >&2
  exit 1
}
mkdir -p "$out"
tgz="$out/com.handretarget-$version.tgz"
stamp=$(git -C "$root" log -1 --format=%ct 2>/dev/null || echo 0)
list=$(mktemp)
trap 'rm -f "$list" "$tgz.tmp"' EXIT
(cd "$pkg" && find . -mindepth 1 -name '.*' -prune -o -type f -print | sed 's|^\./||' | LC_ALL=C sort) > "$list"
tar -C "$pkg" --transform 's|^|package/|' --owner=0 --group=0 --numeric-owner --mtime="@$stamp" \
    --mode='u+rw,go+r,go-w' --no-recursion -cf - -T "$list" | gzip -n -9 > "$tgz.tmp"
mv "$tgz.tmp" "$tgz"
echo "wrote $tgz ($(wc -l < "$list") files, $(du -k "$tgz" | cut -f1) KiB)"
