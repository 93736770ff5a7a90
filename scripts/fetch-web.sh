#!/usr/bin/env bash
# Installs the JavaScript components TOC Studio uses, at the versions web/package-lock.json
# pins, from the npm registry into the web cache:
#   @google/model-viewer   the 3D viewer `toc-studio share` inlines into its pages (Apache-2.0)
#   playwright-core        drives headless Chromium in the browser tests (Apache-2.0)
#   gltf-validator         the Khronos glTF validator the tests run on exported GLBs (Apache-2.0)
# The cache is $TOC_STUDIO_WEB_DIR, else $XDG_CACHE_HOME/toc-studio/web, else
# ~/.cache/toc-studio/web (the same rule as the program's). Nothing is committed; an install
# that matches the lock file is not repeated.
set -euo pipefail
case "${1:-}" in
  -h|--help) sed -n '2,10p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
esac
src="$(cd "$(dirname "$0")/../web" && pwd)"
cache="${TOC_STUDIO_WEB_DIR:-${XDG_CACHE_HOME:-$HOME/.cache}/toc-studio/web}"
command -v npm >/dev/null || { echo "fetch-web: npm (Node.js) is needed; install Debian's nodejs and npm" >&2; exit 1; }
mkdir -p "$cache"
if [ -f "$cache/.complete" ] && cmp -s "$src/package-lock.json" "$cache/package-lock.json"; then
  echo "fetch-web: already in $cache" >&2
  exit 0
fi
rm -f "$cache/.complete"
cp "$src/package.json" "$src/package-lock.json" "$cache/"
echo "fetch-web: npm ci into $cache" >&2
(cd "$cache" && npm ci --no-audit --no-fund --loglevel=error) \
  || { echo "fetch-web: npm ci failed (network?)" >&2; exit 1; }
touch "$cache/.complete"
