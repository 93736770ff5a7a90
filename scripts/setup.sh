#!/usr/bin/env bash
# Installs the Debian packages TOC Studio needs (only those missing), on a fresh machine.
# Build: a C toolchain. Headless rendering and tests: Mesa's software Vulkan (lavapipe).
# Window (xvfb-run toc-studio): X11/xkb client libraries and Xvfb.
# Shared pages (toc-studio share --pdf) and their browser tests: Chromium, Node.js and npm.
set -euo pipefail
pkgs=(build-essential pkg-config
      mesa-vulkan-drivers libvulkan1 libegl1 libegl-mesa0 libgl1-mesa-dri
      xvfb xauth libx11-6 libx11-xcb1 libxcursor1 libxi6 libxrandr2 libxkbcommon0
      libxkbcommon-x11-0 libwayland-client0 libgl1 libglx-mesa0
      chromium)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
# Node.js with npm may come from elsewhere than Debian (its own packages bundle npm).
command -v npm >/dev/null || missing+=(nodejs npm)
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}" >&2
  SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
command -v cargo >/dev/null || { echo "setup: cargo not found; install Rust 1.95+ (rustup)" >&2; exit 1; }
# Third-party robot files (Stretch 3, Panda, JACO2) into the robot cache; the PR2 needs none,
# so a machine without network still has a working program (their tests then say what to run).
"$(dirname "$0")/fetch-robots.sh" all >/dev/null || echo "setup: could not fetch the robot files; the PR2 works without them (retry: scripts/fetch-robots.sh)" >&2
# The 3D viewer for shared pages and the browser-test tools (npm, pinned by web/package-lock.json)
# into the web cache; without them `share` says what to run and the browser tests skip.
"$(dirname "$0")/fetch-web.sh" || echo "setup: could not install the web components (retry: scripts/fetch-web.sh)" >&2
