// Bath kicks, one invocation per grain (includes common, philox, accum).
// Counter = (stream 2, global grain index r·N + i, step lo, step hi), key =
// seed: a kick depends only on the seed, the grain and the step. White mode:
// every grain gets a Gaussian kick of standard deviation √(Γ h) per
// component; Poisson mode: the number k of the grain's kicks within the step
// is drawn from the Poisson distribution of mean λ = h/τ, and the grain gets
// their sum, one Gaussian kick of standard deviation √(k Γ τ), so the bath
// injects Γ on average whatever h/τ. Dispatched only when the scene has a
// bath.

override WHITE: bool = false;

@group(0) @binding(1) var<uniform> stepu: StepUniform;
@group(0) @binding(2) var<storage, read_write> clock: Clock;
@group(0) @binding(4) var<storage, read_write> state: array<vec4<f32>>;

const STREAM_STEP_KICK: u32 = 2u;
// Largest number of kicks a grain takes in one step: P(k > 64) < 10⁻³⁰ for
// any λ the dt limit allows (λ = h/τ ≤ 10).
const MAX_KICKS: u32 = 64u;

// Number of kicks for a uniform u in (0, 1]: the count of j ≥ 0 with
// u ≤ S(j) = P(k > j), which is Poisson(λ) distributed. S(0) = 1 − e^{−λ} is
// the host's kick_prob, so whether a grain is kicked at all is decided as
// with a single kick, and each further kick costs one term.
fn poisson_count(u: f32) -> u32 {
    var k = 0u;
    var survival = stepu.kick_prob;
    var term = 1.0 - stepu.kick_prob;
    while (u <= survival && k < MAX_KICKS) {
        k = k + 1u;
        term = term * stepu.kick_mean / f32(k);
        survival = survival - term;
    }
    return k;
}

@compute @workgroup_size(GRAIN_WG)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let i = wid.x * GRAIN_WG + lid;
    let r = wid.y;
    if (i < params.grains) {
        let g = r * params.grains + i;
        let w = philox4x32_10(
            vec4<u32>(STREAM_STEP_KICK, g, clock.step_lo, clock.step_hi),
            vec2<u32>(params.key0, params.key1),
        );
        var kicks = 1u;
        if (!WHITE) {
            kicks = poisson_count(unit24(w.x));
        }
        if (kicks > 0u) {
            let sigma = stepu.kick_sigma * sqrt(f32(kicks));
            let dv = sigma * box_muller(unit24(w.z), unit24(w.w));
            let s = state[g];
            let v = s.zw;
            state[g] = vec4<f32>(s.xy, v + dv);
            acc_fixed(Q_INJECTED, dot(v, dv) + 0.5 * dot(dv, dv));
            acc_count(Q_KICKS, kicks);
        }
    }
    acc_flush(lid, r);
}
