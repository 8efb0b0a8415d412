#!/usr/bin/env bash
# GPU benchmark on a lent device machine, prepared to fit a short lease.
# The device has no Rust toolchain and no network: build here, strip, and
# carry the binary (and the Vulkan loader packages, see the device notes):
#   cargo build --release && strip -o target/casimir-stripped target/release/casimir
#   run: bash scripts/device-bench.sh   carry: ["target/casimir-stripped", ".gl"]
# Results go to $OUT/gpu-bench.txt (and stdout).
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
{
    nvidia-smi --query-gpu=name,driver_version --format=csv,noheader 2>/dev/null || true
    # Grain-steps/s against N (single replica), then a small box filled by replicas.
    "$bin" bench --engine gpu --scaling --steps 500
    "$bin" bench --engine gpu --preset paper-l60 --set run.engine=gpu --set run.replicas=256 --steps 500
    # Event engine on the device's CPU, for scale.
    "$bin" bench --collisions 5000000
    # What accuracy costs on this GPU: the dt sweep of paper-l60 in both bath
    # modes against 16 event-engine seeds (one per core), 64 GPU replicas.
    # Set CASIMIR_SKIP_SWEEP=1 to leave it out of a short lease.
    if [ -z "${CASIMIR_SKIP_SWEEP:-}" ]; then
        "$bin" accuracy --preset paper-l60 --set run.engine=gpu --set run.replicas=64 \
            --set run.duration=200 --set run.equilibration=20 --event-seeds 16 \
            --quiet --out "${OUT:-.}/accuracy-paper-l60"
    fi
} 2>&1 | grep -v XDG_RUNTIME_DIR | tee "$out"
