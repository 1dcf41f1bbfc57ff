#!/usr/bin/env bash
# Regenerates samples/demo_child.npz (the recording `psp demo` runs on): the Bandai-2 test clip
# "walk_normal_022" on a realistic 5.4-year-old girl (114 cm) with realistic sensor noise, 10 s.
# Needs ../shared/data (or PSP_DATA_DIR).
set -euo pipefail
cd "$(dirname "$0")/.."
DATA=${PSP_DATA_DIR:-$(realpath -m ../shared/data)}
T=$(mktemp -d)
./build/bin/psp synth --motions "$DATA/mocap/bandai-namco-2.tar.xz" --split test --bodies 1 --mode realistic \
  --age-range 5 7 --noise realistic --seed 41 --data "$DATA" --out "$T"
./build/bin/psp make-recording "$T/test/dataset-2_walk_normal_022__b0.npz" samples/demo_child.npz --seconds 10
rm -rf "$T"
