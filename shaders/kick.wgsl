// Bath kicks (include; needs common, philox, accum). Counter = (stream 2,
// global grain index r·N + i, step lo, step hi), key = seed: a kick depends
// only on the seed, the grain and the step. White mode: every grain gets a
// Gaussian kick of standard deviation √(Γ h) per component; Poisson mode:
// the number k of the grain's kicks within the step is drawn from the
// Poisson distribution of mean λ = h/τ, and the grain gets their sum, one
// Gaussian kick of standard deviation √(k Γ τ), so the bath injects Γ on
// average whatever h/τ. A step's kicks come at its start: the first step of
// a submission is kicked by the bin kernel, every later one by the finish
// kernel of the step before it. Compiled in only where the scene has a bath
// (BATH).

override BATH: bool = false;
override WHITE: bool = false;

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

// Velocity v of grain g after its kicks of the step with counter
// (lo, hi); the injected energy and the kicks go to the workgroup's sums.
fn kick(g: u32, v: vec2<f32>, lo: u32, hi: u32) -> vec2<f32> {
    let w = philox4x32_10(
        vec4<u32>(STREAM_STEP_KICK, g, lo, hi),
        vec2<u32>(params.key0, params.key1),
    );
    var kicks = 1u;
    if (!WHITE) {
        kicks = poisson_count(unit24(w.x));
    }
    if (kicks == 0u) {
        return v;
    }
    let sigma = stepu.kick_sigma * sqrt(f32(kicks));
    let dv = sigma * box_muller(unit24(w.z), unit24(w.w));
    acc_fixed(Q_INJECTED, dot(v, dv) + 0.5 * dot(dv, dv));
    acc_count(Q_KICKS, kicks);
    return v + dv;
}
