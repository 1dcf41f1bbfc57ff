#!/usr/bin/env bash
# libFuzzer (Debian's clang 14) on every reader of untrusted input: BVH, ASF/AMC, npz (archive,
# IMU recording, SMPL / AMASS motion), the recording CSV, JSON joint maps, calibration and body files,
# the native UDP and SlimeVR packet parsers, the viewer's HTTP request line and the WebSocket
# handshake and client frames, and the vendor tables of psp import (x-IMU3 folders, column-map CSV, BIDS motion).
# Harnesses in tests/fuzz/, seed corpus from the samples and tests, built into build-fuzz/ with
# -fsanitize=fuzzer,address,undefined. Any crash, sanitizer report, leak or timeout fails.
#   scripts/fuzz.sh [SECONDS per target (default 30)] [TARGET...]
# Findings are kept in build-fuzz/findings/<target>/; the corpora grow in build-fuzz/corpus/.
set -euo pipefail
cd "$(dirname "$0")/.."
REPO=$(pwd)
SECONDS_PER=${1:-30}
shift || true
TARGETS=${*:-"bvh asf_amc npz recording_csv json packets websocket tables"}
B=build-fuzz
mkdir -p $B/obj $B/corpus $B/findings
CXX=${CXX_FUZZ:-clang++}
FLAGS="-std=c++17 -O1 -g -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -I$REPO/src -I/usr/include/eigen3 -DPSP_SOURCE_DIR=\"$REPO\""
SRC="core/rotation core/progress body/skeleton body/motion body/kinematics body/body_tables body/generated/body_tables_data body/imu_sites body/growth body/user_body body/body_model body/mpfb2 body/skinning body/mass_properties core/text_reader io/sensor_streams io/column_map io/bids_motion io/imu_csv io/bvh io/asf_amc
     io/source_skeleton io/npz io/smpl_npz io/imu_recording retarget/name_maps live/native_protocol live/slimevr net/udp live/websocket
     view/http_server pipeline/calibration"
objs=()
jobs=0
for s in $SRC; do  # the readers and what they need, compiled once, one per core at a time
  o=$B/obj/${s//\//_}.o
  if [ ! -f "$o" ] || [ "src/$s.cpp" -nt "$o" ]; then
    if [ $jobs -ge "$(nproc)" ]; then wait -n; jobs=$((jobs - 1)); fi
    $CXX $FLAGS -c "src/$s.cpp" -o "$o" &
    jobs=$((jobs + 1))
  fi
  objs+=("$o")
done
while [ $jobs -gt 0 ]; do wait -n; jobs=$((jobs - 1)); done  # set -e: a failed compile stops here
seed() {  # TARGET: a few valid inputs to start from
  local d=$B/corpus/$1; mkdir -p "$d"
  case $1 in
    bvh) cp samples/hop_wave.bvh tests/fixtures/garbage.bvh "$d/" ;;
    asf_amc) [ -f "$d/seed" ] || printf ':version 1.10\n:name x\n:units\n  mass 1.0\n  length 0.45\n  angle deg\n:root\n  order TX TY TZ RX RY RZ\n  axis XYZ\n  position 0 0 0\n  orientation 0 0 0\n:bonedata\n  begin\n    id 1\n    name lfemur\n    direction 0 -1 0\n    length 7\n    axis 0 0 0 XYZ\n    dof rx ry rz\n  end\n:hierarchy\n  begin\n    root lfemur\n  end\n#amc\n:FULLY-SPECIFIED\n:DEGREES\n1\nroot 0 0 0 0 0 0\nlfemur 10 0 0\n' > "$d/seed" ;;
    npz) cp samples/demo_child.npz "$d/" 2>/dev/null || true ;;
    recording_csv) [ -f "$d/seed" ] || printf 'time,sensor,qw,qx,qy,qz,ax,ay,az,gx,gy,gz\n0,left_forearm,1,0,0,0,0,0,0,0,0,0\n' > "$d/seed" ;;
    json) [ -f "$d/seed" ] || printf '{"Pelvis": "Pelvis", "L_Hip": "L_Hip", "R_Hip": "R_Hip"}' > "$d/seed"
          cp tests/fixtures/body_child.json "$d/" ;;
    packets) [ -f "$d/seed" ] || printf '\002GET /index.html HTTP/1.1\r\n\r\n' > "$d/seed" ;;
    tables) [ -f "$d/seed" ] || printf '\001t,ax,ay,az,gx,gy,gz,qw,qx,qy,qz\n0,0,1,0,0.1,0,0,1,0,0,0\n0.01,0,1,0,0.1,0,0,1,0,0,0\n' > "$d/seed"
          [ -f "$d/seed_ximu3" ] || printf '\000Timestamp (us),a,b,c,d,e,f\n0,1,0,0,0,1,0\n20000,1,0,0,0,1,0\n' > "$d/seed_ximu3"
          [ -f "$d/seed_bids_channels" ] || printf '\002name\tcomponent\ttype\ttracked_point\tunits\nax\tx\tACCEL\tLeftShank\tg\nay\ty\tACCEL\tLeftShank\tg\naz\tz\tACCEL\tLeftShank\tg\ngx\tx\tGYRO\tLeftShank\tdeg/s\ngy\ty\tGYRO\tLeftShank\tdeg/s\ngz\tz\tGYRO\tLeftShank\tdeg/s\n' > "$d/seed_bids_channels"
          [ -f "$d/seed_bids_motion" ] || printf '\x030\t1\t0\t0.1\t0.2\t0.3\n0\t1.01\tn/a\t0.1\t0.2\t0.3\n' > "$d/seed_bids_motion" ;;
    websocket) [ -f "$d/seed" ] || printf 'GET / HTTP/1.1\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n\r\n\x89\x80abcd' > "$d/seed" ;;
  esac
}
status=0
for t in $TARGETS; do
  bin=$B/fuzz_$t
  if [ ! -f "$bin" ] || [ "tests/fuzz/fuzz_$t.cpp" -nt "$bin" ] || [ -n "$(find "${objs[@]}" -newer "$bin" 2>/dev/null)" ]; then
    $CXX $FLAGS -fsanitize=fuzzer "tests/fuzz/fuzz_$t.cpp" "${objs[@]}" -lfmt -lzip -lz -lpthread -o "$bin"
  fi
  seed "$t"
  mkdir -p $B/findings/$t
  echo "== fuzz $t for ${SECONDS_PER} s" >&2
  if ! ASAN_OPTIONS=detect_leaks=1 "$bin" $B/corpus/$t -max_total_time="$SECONDS_PER" -timeout=10 -rss_limit_mb=2048 \
       -artifact_prefix=$B/findings/$t/ -print_final_stats=1 2> $B/fuzz_$t.log; then
    echo "fuzz $t: FINDING (build-fuzz/fuzz_$t.log, build-fuzz/findings/$t/)" >&2
    tail -30 $B/fuzz_$t.log >&2
    status=1
  else
    grep -E "stat::number_of_executed_units|cov:" $B/fuzz_$t.log | tail -1 >&2
  fi
done
exit $status
