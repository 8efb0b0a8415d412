// Bath kicks, one invocation per grain (includes common, philox, accum).
// Counter = (stream 2, global grain index r·N + i, step lo, step hi), key =
// seed: a kick depends only on the seed, the grain and the step. White mode:
// every grain gets a Gaussian kick of standard deviation √(Γ h) per
// component; Poisson mode: with probability 1 − exp(−h/τ) a kick of standard
// deviation √(Γ τ). Dispatched only when the scene has a bath.

override WHITE: bool = false;

@group(0) @binding(1) var<uniform> stepu: StepUniform;
@group(0) @binding(2) var<storage, read_write> clock: Clock;
@group(0) @binding(4) var<storage, read_write> state: array<vec4<f32>>;

const STREAM_STEP_KICK: u32 = 2u;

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
        var kicked = true;
        if (!WHITE) {
            kicked = unit24(w.x) <= stepu.kick_prob;
        }
        if (kicked) {
            let dv = stepu.kick_sigma * box_muller(unit24(w.z), unit24(w.w));
            let s = state[g];
            let v = s.zw;
            state[g] = vec4<f32>(s.xy, v + dv);
            acc_fixed(Q_INJECTED, dot(v, dv) + 0.5 * dot(dv, dv));
            acc_count(Q_KICKS, 1u);
        }
    }
    acc_flush(lid, r);
}
