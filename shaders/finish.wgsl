// End of a step, one invocation per grain and per cell (includes common,
// philox, accum, contacts, kick): round 2's contacts are made as in round 1
// (a grain's line is its state, or its round-1 line if MOVED), each grain
// goes to the end of its line, x = p + v h, wrapped into the box, and the
// next state is written to the other state buffer (no grain reads another's
// output in the same pass). ½v²·h is added to ∫E dt (the end-of-step
// energy; the resolve kernels have added the energy each contact
// dissipated times its time in the step) and, after the last step of an
// interval (LAST), ½v² to the end energy. Where the scene can change the
// total momentum (MOMENTUM: a bath or intruders), v is added to the step's
// Σv scratch. Grains faster than skin/dt are counted (the host refuses the
// interval). A moved grain clears its cell's round-1 mark, and each
// invocation clears its cell's count of this step's cell list.
// NEXT (every step of a submission but its last): the grain also takes its
// slot in the next step's cell list (as shaders/bin.wgsl) and, with a bath
// (BATH), gets the next step's kicks (counter: the step number, which the
// search of round 1 advanced), after the energy of this one was summed.

override NEXT: bool = false;
override LAST: bool = false;
override MOMENTUM: bool = false;

@group(0) @binding(4) var<storage, read> state: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read> traj: array<vec4<f32>>;
@group(0) @binding(6) var<storage, read_write> state_out: array<vec4<f32>>;
@group(0) @binding(7) var<storage, read_write> counts: array<u32>;
@group(0) @binding(8) var<storage, read_write> counts_next: array<atomic<u32>>;
@group(0) @binding(11) var<storage, read_write> slots: array<u32>;
@group(0) @binding(14) var<storage, read> earliest: array<vec2<u32>>;
@group(0) @binding(15) var<storage, read> info: array<u32>;
@group(0) @binding(16) var<storage, read_write> info_next: array<u32>;
@group(0) @binding(17) var<storage, read_write> dirty: array<atomic<u32>>;

@compute @workgroup_size(GRAIN_WG)
fn main(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = item_index(wid, nwg, lid);
    let r = wid.z;
    if (i < params.cells) {
        counts[r * params.cells + i] = 0u;
    }
    if (i < params.grains) {
        let g = r * params.grains + i;
        let inf = info[g];
        let moved = (inf & MOVED) != 0u;
        var me: vec4<f32>;
        if (moved) {
            me = traj[g];
            atomicStore(&dirty[inf & ~MOVED], 0u);
        } else {
            me = state[g];
        }
        var line = me;
        let e = earliest[g];
        if (e.y != NO_PARTNER) {
            let intruder = (e.y & INTRUDER_FLAG) != 0u;
            if (intruder || earliest[e.y].y == g) {
                var other = me;
                if (!intruder) {
                    if ((info[e.y] & MOVED) != 0u) {
                        other = traj[e.y];
                    } else {
                        other = state[e.y];
                    }
                }
                line = collide(g, me, e, other).line;
            }
        }
        let h = stepu.h;
        let v = line.zw;
        let l = vec2<f32>(params.lx, params.ly);
        var x = line.xy + v * h;
        x = x - l * floor(x / l);
        x = select(x, x - l, x >= l);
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
        var vnext = v;
        if (NEXT) {
            let c = cell_of(r, x);
            let k = atomicAdd(&counts_next[c], 1u);
            if (k < params.cap) {
                slots[c * params.cap + k] = g;
            } else {
                atomicAdd(&clock.overflow, 1u);
            }
            info_next[g] = c;
            if (BATH) {
                vnext = kick(g, v, clock.step_lo, clock.step_hi);
            }
        }
        state_out[g] = vec4<f32>(x, vnext);
    }
    acc_flush(lid, r);
}
