// Deterministic accumulation of the observables. WGSL has no float atomics,
// so every contribution is converted to a 64-bit fixed-point integer
// (round(x·2³²), two's complement, as (lo, hi) words), summed per workgroup
// in shared 96-bit integer atomics and flushed once per workgroup into the
// replica's 96-bit global accumulators. Integer addition is associative, so
// the sum does not depend on thread scheduling and equals the CPU twin's
// exactly. Counts are added as plain integers. Keep the slot numbers in sync
// with src/engine/gpu/layout.rs.

const Q_KE_INTEGRAL: u32 = 0u;
const Q_KE_END: u32 = 1u;
const Q_COLLISIONS: u32 = 2u;
const Q_INTRUDER_HITS: u32 = 3u;
const Q_KICKS: u32 = 4u;
const Q_GUARDED: u32 = 5u;
const Q_VIRIAL: u32 = 6u;
const Q_INJECTED: u32 = 7u;
const Q_DISSIPATED: u32 = 8u;
// Σ over steps of |P_end|²·h/N, P the replica's total momentum (fixed point).
const Q_P2_INTEGRAL: u32 = 9u;
// Scratch: Σv of the step's grains (fixed point), folded into Q_P2_INTEGRAL
// and cleared by fold_momentum after the step (in the next step's resolve
// kernel, or the momentum kernel after a submission's last step).
const Q_PX: u32 = 10u;
const Q_PY: u32 = 11u;
// Σ g_n² over grain–grain contacts, g_n the relative normal speed before
// the contact (fixed point).
const Q_NORMAL_SPEED2: u32 = 12u;
// The part of Q_NORMAL_SPEED2 from contacts the collapse guard made elastic.
const Q_GUARDED_SPEED2: u32 = 13u;
const Q_MOMENTUM: u32 = 14u;
const Q_MAX: u32 = Q_MOMENTUM + 2u * MAX_INTRUDERS;

// Quantities of this scene: 14 + 2 × intruders.
override QUANTITIES: u32 = 14u;

@group(0) @binding(12) var<storage, read_write> acc: array<atomic<u32>>;
var<workgroup> wacc: array<atomic<u32>, 3u * Q_MAX>;

// round(x·2³²) as a two's-complement 64-bit integer (lo, hi); |x| < 2³¹.
// The scaling is exact; the split of |y| is exact because y mod 2³² only
// has bits inside y's 24-bit mantissa.
fn to_fixed(x: f32) -> vec2<u32> {
    let y = round(x * 4294967296.0);
    let a = abs(y);
    let hi = floor(a * (1.0 / 4294967296.0));
    let lo = a - hi * 4294967296.0;
    var l = u32(lo);
    var h = u32(hi);
    if (y < 0.0) {
        l = ~l + 1u;
        h = ~h + select(0u, 1u, l == 0u);
    }
    return vec2<u32>(l, h);
}

// Adds the signed 64-bit (lo, hi) to workgroup accumulator q. The carries
// are found from each atomic's old value, so concurrent adds stay exact.
fn wg_add(q: u32, lo: u32, hi: u32) {
    let b = 3u * q;
    var c2 = select(0u, 0xFFFFFFFFu, (hi >> 31u) == 1u);
    if (lo != 0u) {
        let o0 = atomicAdd(&wacc[b], lo);
        if (o0 + lo < o0) {
            let o1b = atomicAdd(&wacc[b + 1u], 1u);
            if (o1b == 0xFFFFFFFFu) {
                c2 = c2 + 1u;
            }
        }
    }
    if (hi != 0u) {
        let o1 = atomicAdd(&wacc[b + 1u], hi);
        if (o1 + hi < o1) {
            c2 = c2 + 1u;
        }
    }
    if (c2 != 0u) {
        atomicAdd(&wacc[b + 2u], c2);
    }
}

fn acc_fixed(q: u32, x: f32) {
    if (x != 0.0) {
        let f = to_fixed(x);
        wg_add(q, f.x, f.y);
    }
}

fn acc_count(q: u32, n: u32) {
    if (n != 0u) {
        wg_add(q, n, 0u);
    }
}

// Adds the 96-bit (w0, w1, w2) to global accumulator word `b`.
fn global_add(b: u32, w0: u32, w1: u32, w2: u32) {
    var c2 = w2;
    if (w0 != 0u) {
        let o0 = atomicAdd(&acc[b], w0);
        if (o0 + w0 < o0) {
            let o1b = atomicAdd(&acc[b + 1u], 1u);
            if (o1b == 0xFFFFFFFFu) {
                c2 = c2 + 1u;
            }
        }
    }
    if (w1 != 0u) {
        let o1 = atomicAdd(&acc[b + 1u], w1);
        if (o1 + w1 < o1) {
            c2 = c2 + 1u;
        }
    }
    if (c2 != 0u) {
        atomicAdd(&acc[b + 2u], c2);
    }
}

// Flushes the workgroup's sums into replica `replica`'s accumulators. Must be
// called by every invocation of the workgroup (it holds a barrier).
fn acc_flush(lid: u32, replica: u32) {
    workgroupBarrier();
    if (lid < QUANTITIES) {
        let b = 3u * lid;
        let w0 = atomicLoad(&wacc[b]);
        let w1 = atomicLoad(&wacc[b + 1u]);
        let w2 = atomicLoad(&wacc[b + 2u]);
        if ((w0 | w1 | w2) != 0u) {
            global_add(3u * (replica * QUANTITIES + lid), w0, w1, w2);
        }
    }
}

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

// End of a step for replica r's total momentum (one invocation, after the
// finish kernel of the step, with that step's h): the step's Σv scratch
// (exact fixed point) is converted to f32, |P|²·h/N is added to
// Q_P2_INTEGRAL (the rectangle rule with the end-of-step momentum, as for
// ∫E dt) and the scratch is cleared for the next step. The host multiplies
// by N. A cleared scratch adds nothing.
//
// Range: |P|² ≤ N Σv² = 2N·E (Cauchy–Schwarz), so the term |P|²·h/N ≤ 2E·h
// fits to_fixed's |x| < 2³¹ while E·h < 2³⁰, whatever the drift; dividing by
// N instead of N² keeps its quantisation (2⁻³² per step) far below the
// thermal |P|²/N ~ T.
fn fold_momentum(r: u32) {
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
