// Test kernel (includes common, accum): grain i of replica r adds value
// r·N + i to quantity i mod QUANTITIES, as a count where the host says so,
// else in fixed point; the host compares the sums with exact integer sums.

@group(0) @binding(4) var<storage, read> values: array<vec4<f32>>;

@compute @workgroup_size(GRAIN_WG)
fn main(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = item_index(wid, nwg, lid);
    let r = wid.z;
    if (i < params.grains) {
        let v = values[r * params.grains + i];
        let q = i % QUANTITIES;
        if (v.y != 0.0) {
            acc_count(q, u32(v.x));
        } else {
            acc_fixed(q, v.x);
        }
    }
    acc_flush(lid, r);
}
