// Each replica's kinetic energy Σ ½v² of the state, one invocation per
// grain (includes common, accum), summed into Q_KE_END exactly as the
// finish kernel of an interval's last step sums it, so that a state the
// host wrote reports the same energy as one the engine reached.

@group(0) @binding(4) var<storage, read> state: array<vec4<f32>>;

@compute @workgroup_size(GRAIN_WG)
fn main(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = item_index(wid, nwg, lid);
    let r = wid.z;
    if (i < params.grains) {
        let v = state[r * params.grains + i].zw;
        acc_fixed(Q_KE_END, 0.5 * dot(v, v));
    }
    acc_flush(lid, r);
}
