#!/usr/bin/env bash
# GPU benchmark for a machine with a GPU and a Vulkan driver: about 8
# minutes in all, every part with its own timeout, so it fits a short
# booking of a shared GPU node.
#
# The machine needs no Rust toolchain and no network. Build the binary on
# a machine that has them, strip it, and copy it with this script:
#   cargo build --release && strip -o target/casimir-stripped target/release/casimir
#   scp target/casimir-stripped scripts/device-bench.sh gpu-node:casimir/
#   ssh gpu-node 'cd casimir && CASIMIR_BIN=./casimir-stripped bash device-bench.sh'
# Where the machine lacks the Vulkan loader (libvulkan1), put its Debian
# packages in .gl/ beside the script: they are unpacked first. Results go to
# $OUT/gpu-bench.txt (OUT defaults to the current folder) and stdout, the
# accuracy sweep's files to $OUT/accuracy-paper-l60.*.
#
# What it measures (docs/gpu-engine.md, "Cost model and throughput"):
# 1. grain-steps/s against N = 10⁴ … 10⁷ grains (one replica, elastic gas at
#    n = 0.366 d⁻²), each line with µs per step, dispatches per step and the
#    fraction of the memory-bandwidth bound reached (the cost model's bytes
#    per grain-step times grain-steps/s, against 3.35 TB/s; the µs per step
#    at N = 10⁴ bound the dispatch overhead from above);
# 2. paper-l60 (bath, α = 0.8, two intruders) with 64, 256 and 1024
#    replicas;
# 3. the event engine on one CPU core of the same machine (collisions/s);
# 4. the cost per grain per t0 of each effect, on both engines, and the
#    event engine's replicas on 2 threads and on every core against one;
# 5. the dt sweep of paper-l60 in both bath modes against 16 event seeds.
# Knobs: CASIMIR_BENCH_SIZES (default 1e4,1e5,1e6,1e7), CASIMIR_BENCH_STEPS
# (200), CASIMIR_BENCH_REPLICAS (64 256 1024), CASIMIR_SKIP_SWEEP=1 leaves
# the sweep out, CASIMIR_BIN the binary.
set -uo pipefail
if ls .gl/*.deb >/dev/null 2>&1; then
    for f in .gl/*.deb; do dpkg -x "$f" /; done
    ldconfig
fi
if [ -f /usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json ]; then
    export VK_DRIVER_FILES=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
fi
bin=${CASIMIR_BIN:-target/casimir-stripped}
out=${OUT:-.}/gpu-bench.txt
sizes=${CASIMIR_BENCH_SIZES:-1e4,1e5,1e6,1e7}
steps=${CASIMIR_BENCH_STEPS:-200}
replicas=${CASIMIR_BENCH_REPLICAS:-64 256 1024}
part() {
    # part SECONDS TITLE COMMAND...: one timed part; a part that runs out of
    # time is reported and the script goes on.
    local limit=$1 title=$2
    shift 2
    echo "== $title"
    local start=$SECONDS
    timeout "$limit" "$@"
    local rc=$?
    [ $rc -eq 124 ] && echo "(stopped after $limit s)"
    echo "-- $title: $((SECONDS - start)) s, exit $rc"
}
{
    nvidia-smi --query-gpu=name,driver_version,memory.total,clocks.max.memory --format=csv,noheader 2>/dev/null || true
    nproc
    part 120 "grain-steps/s against N (one replica)" \
        "$bin" bench --engine gpu --steps "$steps" --sizes "$sizes"
    for k in $replicas; do
        part 40 "paper-l60 × $k replicas" \
            "$bin" bench --engine gpu --preset paper-l60 --set run.replicas="$k" --steps 500
    done
    part 40 "event engine, one core" "$bin" bench --collisions 5000000
    part 45 "effects, event engine" "$bin" bench --effects --engine event
    # The event engine on every core: R replicas of paper-l60 on R threads
    # against one, for R = 2 and all cores (README, "Using every core").
    for r in 2 "$(nproc)"; do
        part 60 "event engine, $r replicas on $r threads" \
            "$bin" bench --preset paper-l60 --replicas "$r"
    done
    part 60 "effects, GPU engine, 256 replicas" \
        "$bin" bench --effects --engine gpu --set run.replicas=256
    # What accuracy costs on this GPU: the dt sweep of paper-l60 in both bath
    # modes against 16 event-engine seeds (one per core), 64 GPU replicas.
    if [ -z "${CASIMIR_SKIP_SWEEP:-}" ]; then
        part 150 "accuracy sweep, paper-l60" \
            "$bin" accuracy --preset paper-l60 --set run.engine=gpu --set run.replicas=64 \
            --set run.duration=100 --set run.equilibration=10 --event-seeds 16 \
            --quiet --out "${OUT:-.}/accuracy-paper-l60"
    fi
} 2>&1 | grep -v XDG_RUNTIME_DIR | tee "$out"
