#!/usr/bin/env bash
# Starts the editor under a virtual X display and saves a screenshot of the window.
# Usage: scripts/screenshot.sh [PROJECT.ron] [OUT.png] [SECONDS]
# Needs: xvfb, imagemagick, a Vulkan driver (mesa-vulkan-drivers gives lavapipe on the CPU).
set -euo pipefail
cd "$(dirname "$0")/.."
project=${1:-projects/wineglass.ron}
out=${2:-docs/editor.png}
wait_s=${3:-25}
bin=target/release/isodecal
[ -x "$bin" ] || cargo build --release
display=:${DISPLAY_NUMBER:-99}
Xvfb "$display" -screen 0 1480x860x24 >/dev/null 2>&1 &
xvfb=$!
trap 'kill "$editor" "$xvfb" 2>/dev/null || true' EXIT
sleep 1
DISPLAY=$display WAYLAND_DISPLAY= "$bin" edit "$project" &
editor=$!
sleep "$wait_s"
DISPLAY=$display import -window root "$out"
echo "wrote $out"
