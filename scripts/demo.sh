#!/usr/bin/env bash
# The main job on the embedded default: the shipped networks track the committed child recording
# (samples/demo_child.npz) with every method and print their errors; PSP's result goes to
# out/demo_psp.bvh and out/demo_psp.png. Also converts and renders the procedural BVH sample.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
./scripts/build.sh
mkdir -p out
./build/bin/psp demo --out out
./build/bin/psp convert samples/hop_wave.bvh out/hop_wave.bvh --report out/hop_wave.json > /dev/null
./build/bin/psp render samples/hop_wave.bvh out/hop_wave.png
echo "wrote out/demo_psp.bvh, out/demo_psp.png, out/hop_wave.bvh, out/hop_wave.png"
