#!/bin/sh
# Regenerates the user guide's pictures (docs/guide.md, "How the pictures are made"):
#   1. one run of the real editor per tools/screenshots/NAME.script (`airpuppet edit` on the
#      demo take with the mouse as the hand, driven by the script, which takes the screenshots);
#   2. `airpuppet render` for each line of tools/screenshots/render.list;
#   3. `airpuppet-plots`: the callouts of the labelled screen and the plots of docs/data/*.csv.
# SCREENSHOTS_OUT=DIR writes there instead of docs/images (the check mode of `make test`).
# Uses target/debug/airpuppet and target/debug/airpuppet-plots (AIRPUPPET_BIN, PLOTS_BIN to
# override), the binaries `cargo test --workspace` builds. Without a display it runs itself
# under xvfb-run. Fails (exit 1, naming the step) when a step fails or a picture is missing.
set -eu

ROOT=$(cd "$(dirname "$0")/.." && pwd)
BIN=${AIRPUPPET_BIN:-$ROOT/target/debug/airpuppet}
PLOTS=${PLOTS_BIN:-$ROOT/target/debug/airpuppet-plots}
OUT=${SCREENSHOTS_OUT:-$ROOT/docs/images}
SCRIPTS=$ROOT/tools/screenshots
TAKE=$ROOT/recordings/demo.take.json

if [ -z "${DISPLAY:-}" ] && [ -z "${WAYLAND_DISPLAY:-}" ]; then
  if [ -z "${SCREENSHOTS_UNDER_XVFB:-}" ] && command -v xvfb-run >/dev/null 2>&1; then
    SCREENSHOTS_UNDER_XVFB=1 exec xvfb-run -a -s "-screen 0 1920x1080x24" "$0" "$@"
  fi
  echo "screenshots: no display and no xvfb-run (install xvfb)" >&2
  exit 1
fi
for b in "$BIN" "$PLOTS"; do
  if [ ! -x "$b" ]; then
    echo "screenshots: $b is missing: build it first (cargo test --workspace --no-run)" >&2
    exit 1
  fi
done

mkdir -p "$OUT"
OUT=$(cd "$OUT" && pwd)
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
trap 'exit 130' INT TERM
# Journals and autosaves of these runs stay in the scratch folder, never in the user's state.
export XDG_STATE_HOME="$WORK/state"
fail() {
  echo "screenshots: $*" >&2
  exit 1
}

# A hand for the recordings: a 120 Hz Leap capture (protocol v6, as the tracking service sends
# it) of a right palm drawing two loops in 8 s, replayed in real time by `--source replay:`.
awk 'BEGIN {
  for (i = 0; i < 960; i++) {
    t = i / 120; a = 6.2831853 * t / 4;
    us = 1000000 + int(t * 1000000);
    printf "{\"currentFrameRate\":120.0,\"id\":%d,\"timestamp\":%d,\"devices\":[],\"gestures\":[],", int(us / 8333), us;
    printf "\"hands\":[{\"id\":3,\"type\":\"right\",\"palmPosition\":[%.3f,%.3f,-10.0],", -60 + 60 * cos(a), 250 + 45 * sin(2 * a);
    printf "\"palmNormal\":[0.0,-1.0,0.0],\"direction\":[0.0,0.0,-1.0],\"grabStrength\":0.0,\"pinchStrength\":0.1,";
    printf "\"confidence\":1.0,\"timeVisible\":1.5}],\"pointables\":[],\"interactionBox\":{\"center\":[0,200,0],\"size\":[235,235,147]}}\n";
  }
}' >"$WORK/hand.jsonl"

# 1. The editor, one run per script, in a scratch folder holding a copy of the demo take as
#    `recordings/demo.take.json` and writing its screenshots to `docs/images/` there (so the
#    pictures show those paths, as in a checkout), then moved to the output folder. A script
#    names its screenshots by file name; `# edit: ARGS` lines add arguments to `airpuppet edit`
#    (`@HAND@` is the capture above); without a `--source` there, the hand is the mouse.
mkdir -p "$WORK/run/recordings" "$WORK/run/docs/images"
for script in "$SCRIPTS"/*.script; do
  name=$(basename "$script" .script)
  args=$(sed -n 's/^# edit: //p' "$script" | tr '\n' ' ' | sed "s|@HAND@|$WORK/hand.jsonl|g")
  case "$args" in *--source*) ;; *) args="--source mouse $args" ;; esac
  shots=$(sed -n 's/^[0-9.]* *screenshot *\([^ #]*\).*/\1/p' "$script" | tr '\n' ' ')
  for s in $shots; do rm -f "$OUT/$s"; done
  sed "s|^\([0-9.]* *screenshot *\)|\1docs/images/|" "$script" >"$WORK/$name.script"
  cp "$TAKE" "$WORK/run/recordings/demo.take.json"
  # shellcheck disable=SC2086 # ARGS are words
  if ! (cd "$WORK/run" && timeout 120 "$BIN" edit recordings/demo.take.json \
        --script "$WORK/$name.script" --exit-after 60 $args >"$WORK/$name.log" 2>&1); then
    sed "s|$WORK/$name.script|tools/screenshots/$name.script|" "$WORK/$name.log" >&2
    fail "tools/screenshots/$name.script: the editor failed"
  fi
  for s in $shots; do
    [ -s "$WORK/run/docs/images/$s" ] || { cat "$WORK/$name.log" >&2; fail "tools/screenshots/$name.script: $s was not written"; }
    mv "$WORK/run/docs/images/$s" "$OUT/$s"
  done
  echo "screenshots: $name: $shots"
done

# 2. Offscreen renders: `PNG ARGS...` per line of render.list.
grep -v '^#' "$SCRIPTS/render.list" | grep -v '^ *$' | while read -r png args; do
  rm -f "$OUT/$png"
  # shellcheck disable=SC2086
  "$BIN" render "$TAKE" --out "$OUT/$png" $args >"$WORK/render.log" 2>&1 ||
    { cat "$WORK/render.log" >&2; fail "tools/screenshots/render.list: $png: render failed"; }
  echo "screenshots: render: $png"
done

# 3. Callouts and plots.
"$PLOTS" label "$OUT/editor.png" "$SCRIPTS/editor.labels" --out "$OUT/editor-labelled.png" ||
  fail "tools/screenshots/editor.labels: labelling failed"
"$PLOTS" filter-tuning "$ROOT/docs/data/filter_tuning.csv" --out "$OUT/plot-filter-tuning.png" ||
  fail "docs/data/filter_tuning.csv: the plot failed"
"$PLOTS" frame-times "$ROOT/docs/data/editor_frames.csv" --out "$OUT/plot-frame-times.png" ||
  fail "docs/data/editor_frames.csv: the plot failed"
echo "screenshots: pictures in $OUT"
