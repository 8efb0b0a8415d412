// End of a step for the total momentum, one invocation per replica (includes
// common, accum), after the finish kernel: the step's Σv scratch (exact
// fixed point) is converted to f32, |P|²·h/N is added to Q_P2_INTEGRAL (the
// rectangle rule with the end-of-step momentum, as for ∫E dt) and the
// scratch is cleared for the next step. The host multiplies by N. Dispatched
// only when the scene has a bath or intruders; otherwise P keeps its initial
// value, zero.
//
// Range: |P|² ≤ N Σv² = 2N·E (Cauchy–Schwarz), so the term |P|²·h/N ≤ 2E·h
// fits to_fixed's |x| < 2³¹ while E·h < 2³⁰, whatever the drift; dividing by
// N instead of N² keeps its quantisation (2⁻³² per step) far below the
// thermal |P|²/N ~ T.

@group(0) @binding(1) var<uniform> stepu: StepUniform;

// A u32 as f32 with a single rounding (both 16-bit halves are exact in f32,
// and the scaling by 2¹⁶ is exact, so a fused multiply-add rounds the same).
fn u32_to_f32(w: u32) -> f32 {
    return f32(w >> 16u) * 65536.0 + f32(w & 0xFFFFu);
}

// The fixed-point accumulator at word `b` as f32: the magnitude of the
// 96-bit two's-complement integer, scaled by 2⁻³², with the sign put back.
fn fixed_to_f32(b: u32) -> f32 {
    var w0 = atomicLoad(&acc[b]);
    var w1 = atomicLoad(&acc[b + 1u]);
    var w2 = atomicLoad(&acc[b + 2u]);
    let neg = (w2 >> 31u) == 1u;
    if (neg) {
        w0 = ~w0 + 1u;
        let c1 = select(0u, 1u, w0 == 0u);
        w1 = ~w1 + c1;
        let c2 = select(0u, 1u, c1 == 1u && w1 == 0u);
        w2 = ~w2 + c2;
    }
    let m = (u32_to_f32(w2) * 4294967296.0 + u32_to_f32(w1))
        + u32_to_f32(w0) * (1.0 / 4294967296.0);
    return select(m, -m, neg);
}

@compute @workgroup_size(GRAIN_WG)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let r = gid.x;
    if (r < params.replicas) {
        let b = 3u * r * QUANTITIES;
        let px = fixed_to_f32(b + 3u * Q_PX);
        let py = fixed_to_f32(b + 3u * Q_PY);
        let p2 = px * px + py * py;
        let f = to_fixed(p2 * stepu.h / f32(params.grains));
        if ((f.x | f.y) != 0u) {
            global_add(b + 3u * Q_P2_INTEGRAL, f.x, f.y, 0u);
        }
        // Q_PX and Q_PY are adjacent: six words.
        for (var k = 0u; k < 6u; k++) {
            atomicStore(&acc[b + 3u * Q_PX + k], 0u);
        }
    }
}
