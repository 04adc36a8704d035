#!/usr/bin/env bash
# The editor driven by real X events, as a person drives it: started under Xvfb with no window
# manager, clicked, dragged and typed at with xdotool; the project it saves is read back and
# checked after each step, and a screenshot kept per step.
# Usage: scripts/desktop_test.sh [OUT_DIR]   (default: target/desktop-test)
# Needs: xvfb, xdotool, imagemagick, a Vulkan driver (mesa-vulkan-drivers: lavapipe on the CPU).
set -euo pipefail
cd "$(dirname "$0")/.."
out=$(realpath -m "${1:-target/desktop-test}")
bin=$(realpath target/release/isodecal)
[ -x "$bin" ] || { echo "build first: cargo build --release" >&2; exit 1; }
rm -rf "$out"
mkdir -p "$out/home"
# A copy of the default project whose paths reach the repository's assets.
project="$out/wineglass.ron"
sed "s|\.\./assets/|$PWD/assets/|g" projects/wineglass.ron >"$project"

display=:${DISPLAY_NUMBER:-93}
Xvfb "$display" -screen 0 1280x800x24 >/dev/null 2>&1 &
xvfb=$!
editor=
cleanup() { kill "$editor" "$xvfb" 2>/dev/null || true; }
trap cleanup EXIT
sleep 1
export DISPLAY=$display
# A home of its own: no recovery files or recent lists from earlier runs.
HOME="$out/home" XDG_RUNTIME_DIR="$out/home" WAYLAND_DISPLAY= "$bin" edit "$project" \
  >"$out/editor.log" 2>&1 &
editor=$!

step=0
fail() {
  echo "FAIL: $*" >&2
  import -window root "$out/failed.png" || true
  exit 1
}
shot() {
  step=$((step + 1))
  import -window root "$(printf '%s/%02d-%s.png' "$out" "$step" "$1")"
}
# Waits until the window is there.
for _ in $(seq 1 60); do
  win=$(xdotool search --name '^isodecal' 2>/dev/null | head -1 || true)
  [ -n "$win" ] && break
  sleep 1
done
[ -n "${win:-}" ] || fail "no editor window"
xdotool windowfocus --sync "$win" 2>/dev/null || true
settle() { sleep "${1:-4}"; }
settle 12
shot started

# 0. Left alone after its first bake, the editor uses at most 3% of a core (it repaints on
# input, a running bake or an animation only).
ticks() { awk '{print $14 + $15}' "/proc/$editor/stat"; }
t0=$(ticks)
sleep 10
t1=$(ticks)
idle=$(( 100 * (t1 - t0) / $(getconf CLK_TCK) / 10 ))
echo "idle editor: ${idle}% of a core over 10 s"
[ "$idle" -le 3 ] || fail "the idle editor uses ${idle}% of a core"

# Types `text` into the field at (x, y) of the properties, replacing what it held.
type_into() {
  xdotool mousemove "$1" "$2" click 1
  sleep 0.5
  xdotool key --window "$win" ctrl+a
  xdotool type --window "$win" -- "$3"
  xdotool key --window "$win" Return
}

# The saved project's text, and one decal's centre.
saved() { xdotool key --window "$win" ctrl+s; sleep 1.5; cat "$project"; }
center_of() { grep -A6 "name: \"$1\"" "$project" | grep -m1 'center:' | tr -d ' '; }
decals() { grep -c '^        ($' "$project" || true; }

# The 3D view sits between the properties (left) and parameter-space (right) panels.
view_x=600
view_y=400
before=$(center_of label)

# 1. A click on the glass places the frame there.
xdotool mousemove "$view_x" 300 click 1
settle
shot placed
saved >/dev/null
placed=$(center_of label)
[ "$placed" != "$before" ] || fail "a click on the model did not move the frame ($placed)"

# 2. Arrow keys nudge it (three steps right).
xdotool mousemove "$view_x" "$view_y"
for _ in 1 2 3; do xdotool key --window "$win" Right; sleep 0.3; done
settle
shot nudged
saved >/dev/null
nudged=$(center_of label)
[ "$nudged" != "$placed" ] || fail "arrow keys did not nudge the frame"

# The label's turn about its view, degrees (as the Rotation field shows it).
rotation_of() {
  python3 - "$project" <<'PY'
import math, re, sys
text = open(sys.argv[1]).read()
decal = text[text.index('name: "label"'):]
def vec(key):
    return [float(x) for x in re.search(key + r": \(([^)]*)\)", decal).group(1).split(",")]
def unit(a):
    n = math.sqrt(sum(x * x for x in a))
    return [x / n for x in a]
def dot(a, b):
    return sum(x * y for x, y in zip(a, b))
def cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
v, up = unit(vec("view")), vec("up")
ref = [0.0, 0.0, 1.0] if abs(v[1]) > 0.95 else [0.0, 1.0, 0.0]
up0 = unit([r - x * dot(ref, v) for r, x in zip(ref, v)])
up = unit([u - x * dot(up, v) for u, x in zip(up, v)])
left = [-x for x in cross(v, up0)]
print(f"{math.degrees(math.atan2(dot(up, left), dot(up, up0))):.2f}")
PY
}

# 2b. The Rotation field turns the decal 20° about its view.
type_into 143 273 20
settle 2
shot turned
saved >/dev/null
turned=$(rotation_of)
python3 -c "import sys; sys.exit(abs($turned - 20) > 0.1)" || fail "the Rotation field gave ${turned}°"

# 3. Shift-drag moves it, and it keeps its 20° turn.
xdotool mousemove "$view_x" "$view_y" keydown shift mousedown 1
for dx in 10 20 30 40; do xdotool mousemove $((view_x + dx)) "$view_y"; sleep 0.1; done
xdotool mouseup 1 keyup shift
settle
shot shift-dragged
saved >/dev/null
dragged=$(center_of label)
[ "$dragged" != "$nudged" ] || fail "shift-drag did not move the frame"
kept=$(rotation_of)
echo "turn after the shift-drag: ${kept}° (was ${turned}°)"
python3 -c "import sys; sys.exit(abs($kept - 20) > 1.5)" || fail "shift-drag turned the decal to ${kept}°"

# 4. Three undos, then one redo (Ctrl+Shift+Z) lands one step after the third undo.
for _ in 1 2 3; do xdotool key --window "$win" ctrl+z; sleep 0.5; done
settle 2
saved >/dev/null
undone=$(center_of label)
[ "$undone" != "$dragged" ] || fail "ctrl+z did nothing"
xdotool key --window "$win" ctrl+shift+z
settle 2
shot redone
saved >/dev/null
redone=$(center_of label)
[ "$redone" != "$undone" ] || fail "ctrl+shift+z after three undos did nothing"

# 5. Edit ▸ Undo from the menu undoes, and the click does not reach the panel under the menu.
count=$(decals)
xdotool mousemove 46 11 click 1
sleep 1
shot edit-menu
undo_y=$(( ${UNDO_Y:-34} ))
xdotool mousemove 60 "$undo_y" click 1
settle 2
saved >/dev/null
menu_undone=$(center_of label)
[ "$menu_undone" == "$undone" ] || fail "Edit > Undo did not undo ($menu_undone, want $undone)"
[ "$(decals)" == "$count" ] || fail "the menu click fell through to the panel beneath (decals $(decals), was $count)"

# 6. A negative width is refused with a message and never baked.
size_before=$(grep -m1 'size:' "$project" | tr -d ' ')
type_into 149 247 -1
sleep 1
shot negative-width
xdotool mousemove "$view_x" 700
saved >/dev/null
[ "$(grep -m1 'size:' "$project" | tr -d ' ')" == "$size_before" ] || fail "a negative width was taken"

# 6b. A View made zero, one component after another, keeps its last non-zero one.
for x in 144 193 243; do
  type_into "$x" 169 0
  sleep 0.5
done
sleep 1
shot zero-view
xdotool mousemove "$view_x" 700
saved >/dev/null
! grep -m1 'view:' "$project" | grep -q 'view: (0.0, 0.0, 0.0)' || fail "a zero view was taken"
grep -m1 'view:' "$project" | grep -q 'view: (0.0, 0.0, -' || fail "the view's first two components were not set"

# 7. Quality: Good picks the network for 0.1% (once the message above has gone).
sleep 4
xdotool mousemove 202 325
sleep 0.5
xdotool click 1
settle 6
shot quality-good
saved >/dev/null
grep -q 'network: "auto"' "$project" || fail "Quality Good did not choose the auto network"

# 8. The period key frames the decal.
xdotool mousemove "$view_x" "$view_y"
xdotool key --window "$win" period
settle 2
shot framed-decal

# 9. Choose… without a desktop portal: the path window lists the images near the project.
xdotool mousemove 261 575 click 1
sleep 2
shot path-window
xdotool mousemove 339 33 click 1
sleep 1

# 10. Add makes a second decal.
xdotool mousemove 76 32 click 1
settle
shot added
saved >/dev/null
[ "$(decals)" -gt "$count" ] || fail "Add made no decal"

echo "desktop test passed: $step screenshots in $out"
