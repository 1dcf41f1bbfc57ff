#!/usr/bin/env bash
# The main job on the embedded default: converts the committed sample motion onto the PSP
# skeleton (60 Hz BVH + report) and renders key frames. Results in out/.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
./scripts/build.sh
mkdir -p out
./build/bin/psp convert samples/hop_wave.bvh out/hop_wave.bvh --report out/hop_wave.json
./build/bin/psp render samples/hop_wave.bvh out/hop_wave.png
echo "wrote out/hop_wave.bvh, out/hop_wave.json, out/hop_wave.png"
