#!/usr/bin/env bash
# Regenerates samples/demo_child.npz (the recording `psp demo` runs on): the Bandai-1 test clip
# "walk_musical_002" on a realistic 5.5-year-old boy (116 cm) with realistic sensor noise.
# Needs ../shared/data (or PSP_DATA_DIR).
set -euo pipefail
cd "$(dirname "$0")/.."
DATA=${PSP_DATA_DIR:-$(realpath -m ../shared/data)}
T=$(mktemp -d)
./build/bin/psp synth --motions "$DATA/mocap/bandai-namco-1.tar.xz" --split test --bodies 1 --mode realistic \
  --age-range 5 7 --noise realistic --seed 41 --data "$DATA" --out "$T"
./build/bin/psp make-recording "$T/test/dataset-1_walk_musical_002__b0.npz" samples/demo_child.npz --seconds 10
rm -rf "$T"
