#!/usr/bin/env bash
# Issue 9's browser test: psp view serves the demo's ground truth, PNP and PSP results; headless
# Chromium (Debian's chromium, driven by playwright-core from the build's npm folder) checks the
# page (viewer/test/viewer_test.mjs); the screenshot stays in OUT/viewer.png. Then the live mode:
# psp live --ws replays the demo recording, psp view --live shows it (OUT/viewer_live.png). Exit 77 (skipped)
# when chromium, node or the viewer build are missing.
set -euo pipefail
PSP=$1 NPM_DIR=$2 SRC=$3 OUT=$4
for need in node "${CHROMIUM:-/usr/bin/chromium}"; do
  command -v "$need" > /dev/null || { echo "SKIP: $need not found (scripts/setup.sh installs it)"; exit 77; }
done
[ -d "$NPM_DIR/node_modules/playwright-core" ] || { echo "SKIP: $NPM_DIR has no playwright-core (build the viewer target)"; exit 77; }
mkdir -p "$OUT"
view_url() {  # PREFIX: the URL psp view (pid $VIEW) prints in PREFIX.out, once it listens
  local url=""
  for _ in $(seq 1 600); do
    url=$(grep -o 'http://127.0.0.1:[0-9]*/' "$1.out" || true)
    [ -n "$url" ] && break
    kill -0 $VIEW 2> /dev/null || break
    sleep 0.1
  done
  [ -n "$url" ] || { echo "psp view did not start" >&2; cat "$1.err" >&2; exit 1; }
  echo "$url"
}
"$PSP" demo --out "$OUT/demo" > "$OUT/demo.log" 2>&1
# the exported bodies pass the Khronos glTF validator (mesh from the data folder if present, and bone boxes)
"$PSP" export "$OUT/demo/demo_psp.npz" --gltf "$OUT/psp.glb" --height 114 --age 5.4 --sex f
"$PSP" export "$SRC/samples/hop_wave.bvh" --gltf "$OUT/boxes.glb" --height 120 --no-mesh
node "$SRC/viewer/test/validate_glb.mjs" "$NPM_DIR" "$OUT/psp.glb" "$OUT/boxes.glb"
D=$OUT/demo
"$PSP" view "$D/demo_gt.npz" "$D/demo_pnp.npz" "$D/demo_psp.npz" --gt "$D/demo_gt.npz" --port 0 --exit-after 300 \
  > "$OUT/view.out" 2> "$OUT/view.err" &
VIEW=$!
trap 'kill $VIEW 2> /dev/null || true' EXIT
URL=$(view_url "$OUT/view")
node "$SRC/viewer/test/viewer_test.mjs" "$NPM_DIR" "$URL" "$OUT"
node "$SRC/viewer/test/viewer_test.mjs" "$NPM_DIR" "$URL" "$OUT" nowebgl
kill $VIEW 2> /dev/null || true

# the files in the other order: every method keeps its colour
"$PSP" view "$D/demo_psp.npz" "$D/demo_pnp.npz" "$D/demo_gt.npz" --gt "$D/demo_gt.npz" --port 0 --exit-after 120 \
  > "$OUT/view_order.out" 2> "$OUT/view_order.err" &
VIEW=$!
URL=$(view_url "$OUT/view_order")
node "$SRC/viewer/test/viewer_test.mjs" "$NPM_DIR" "$URL" "$OUT" order
kill $VIEW 2> /dev/null || true

# live mode: psp live replays the demo recording at real rate with --ws; the page follows it
WS=$((20000 + RANDOM % 30000))
"$PSP" live --source "replay:$SRC/samples/demo_child.npz@1" --height 114 --ws $WS --status 0 --idle-stop 1 \
  > "$OUT/live.out" 2>&1 < /dev/null &
LIVE=$!
"$PSP" view --live $WS --port 0 --exit-after 120 > "$OUT/view_live.out" 2> "$OUT/view_live.err" &
VIEW=$!
trap 'kill $VIEW $LIVE 2> /dev/null || true' EXIT
URL=$(view_url "$OUT/view_live")
node "$SRC/viewer/test/viewer_test.mjs" "$NPM_DIR" "$URL" "$OUT" live
