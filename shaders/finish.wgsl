// End of a step, one invocation per grain (includes common, accum): each
// grain goes to the end of its line, x = p + v h, wrapped into the box;
// ½v²·h is added to ∫E dt (the end-of-step energy; the resolve kernel has
// added the energy each contact dissipated times its time in the step) and,
// after the last step of an interval (LAST), ½v² to the end energy.
// Where the scene can change the total momentum (MOMENTUM: a bath or
// intruders), v is added to the step's Σv scratch for the momentum kernel.
// Grains faster than skin/dt are counted (the host refuses the interval),
// and the first invocation advances the step counter.

override LAST: bool = false;
override MOMENTUM: bool = false;

@group(0) @binding(1) var<uniform> stepu: StepUniform;
@group(0) @binding(2) var<storage, read_write> clock: Clock;
@group(0) @binding(4) var<storage, read_write> state: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read> traj: array<vec4<f32>>;

@compute @workgroup_size(GRAIN_WG)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let i = wid.x * GRAIN_WG + lid;
    let r = wid.y;
    if (i < params.grains) {
        let g = r * params.grains + i;
        let h = stepu.h;
        let s = traj[g];
        let v = s.zw;
        let l = vec2<f32>(params.lx, params.ly);
        var x = s.xy + v * h;
        x = x - l * floor(x / l);
        x = select(x, x - l, x >= l);
        state[g] = vec4<f32>(x, v);
        let ke = 0.5 * dot(v, v);
        acc_fixed(Q_KE_INTEGRAL, ke * h);
        if (LAST) {
            acc_fixed(Q_KE_END, ke);
        }
        if (MOMENTUM) {
            acc_fixed(Q_PX, v.x);
            acc_fixed(Q_PY, v.y);
        }
        if (length(v) * params.dt > params.skin) {
            atomicAdd(&clock.too_fast, 1u);
        }
        if (g == 0u) {
            clock.step_lo = clock.step_lo + 1u;
            if (clock.step_lo == 0u) {
                clock.step_hi = clock.step_hi + 1u;
            }
        }
    }
    acc_flush(lid, r);
}
