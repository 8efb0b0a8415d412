// Contact resolution, round 1, one invocation per grain (includes common,
// accum, contacts): a grain whose earliest contact is an intruder, or whose
// earliest partner has it as earliest partner too (mutual), collides at
// that time (contacts.wgsl `collide`). Only a grain that collided writes:
// its new line and local time, the MOVED flag in its info word, and a mark
// on its cell (`dirty`), which tells round 2 where lines changed; every
// other grain's line is still its state. Reads the state and writes the
// lines (no grain reads another's output in the same pass).
// With MOMENTUM, the first workgroup of each replica also folds the last
// step's Σv into ∫|P|² dt (accum.wgsl `fold_momentum`): that step's
// finish kernel has completed.

override MOMENTUM: bool = false;

@group(0) @binding(4) var<storage, read> state: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read_write> traj: array<vec4<f32>>;
@group(0) @binding(13) var<storage, read_write> tloc: array<f32>;
@group(0) @binding(14) var<storage, read> earliest: array<vec2<u32>>;
@group(0) @binding(15) var<storage, read_write> info: array<u32>;
@group(0) @binding(17) var<storage, read_write> dirty: array<atomic<u32>>;

@compute @workgroup_size(GRAIN_WG)
fn main(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = item_index(wid, nwg, lid);
    let r = wid.z;
    if (MOMENTUM && i == 0u) {
        fold_momentum(r);
    }
    if (i < params.grains) {
        let g = r * params.grains + i;
        let e = earliest[g];
        if (e.y != NO_PARTNER) {
            let intruder = (e.y & INTRUDER_FLAG) != 0u;
            if (intruder || earliest[e.y].y == g) {
                let me = state[g];
                var other = me;
                if (!intruder) {
                    other = state[e.y];
                }
                let hit = collide(g, me, e, other);
                if (hit.hit) {
                    traj[g] = hit.line;
                    tloc[g] = bitcast<f32>(e.x);
                    let c = info[g];
                    info[g] = c | MOVED;
                    atomicStore(&dirty[c], 1u);
                }
            }
        }
    }
    acc_flush(lid, r);
}
