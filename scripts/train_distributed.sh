#!/usr/bin/env bash
# Data-parallel `psp train` on one machine (issue 19, docs/distributed.md): starts N ranks of the
# same command with RANK / WORLD_SIZE / MASTER_ADDR / MASTER_PORT set, as torchrun would; each
# rank trains --batch sequences per step (the job's batch is N x that), rank 0 writes the output.
# If one rank fails, the others are stopped and the script fails with its exit code.
#   scripts/train_distributed.sh N --net ra --data DIR... --val DIR --out DIR [psp train options]
# Environment: PSP_BIN (default build/bin/psp), MASTER_PORT (default 29500).
set -uo pipefail
cd "$(dirname "$0")/.."
N=${1:?usage: scripts/train_distributed.sh N PSP_TRAIN_ARGS...}
shift
P=${PSP_BIN:-build/bin/psp}
PORT=${MASTER_PORT:-29500}
pids=()
for ((r = 0; r < N; r++)); do
  RANK=$r WORLD_SIZE=$N LOCAL_RANK=$r MASTER_ADDR=127.0.0.1 MASTER_PORT=$PORT "$P" train "$@" &
  pids+=($!)
done
status=0
while [ ${#pids[@]} -gt 0 ]; do
  wait -n -p done_pid "${pids[@]}"; rc=$?
  pids=("${pids[@]/$done_pid}"); pids=(${pids[@]})
  if [ $rc -ne 0 ]; then
    echo "train_distributed: a rank (pid $done_pid) failed with $rc; stopping the others" >&2
    [ ${#pids[@]} -gt 0 ] && kill "${pids[@]}" 2>/dev/null
    status=$rc
  fi
done
exit $status
