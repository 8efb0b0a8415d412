// The start of a submission, one invocation per grain (includes common,
// philox, accum, kick): the kicks of its first step (BATH), in place, and
// the cell list of that step: each grain takes a slot of its cell
// (atomicAdd on the cell's count) and records the cell in its info word.
// The order of a cell's slots depends on scheduling; nothing depends on it
// (the contact search takes the minimum over a cell's grains, with ties
// broken by index). A grain that finds its cell full (params.cap) is counted
// in clock.overflow and the host refuses the interval. The counts were
// cleared by the finish kernel of the step that last used them. Every later
// step's cell list is built by the finish kernel of the step before it.

@group(0) @binding(4) var<storage, read_write> state: array<vec4<f32>>;
@group(0) @binding(7) var<storage, read_write> counts: array<atomic<u32>>;
@group(0) @binding(11) var<storage, read_write> slots: array<u32>;
@group(0) @binding(15) var<storage, read_write> info: array<u32>;

@compute @workgroup_size(GRAIN_WG)
fn main(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = item_index(wid, nwg, lid);
    let r = wid.z;
    if (i < params.grains) {
        let g = r * params.grains + i;
        let s = state[g];
        if (BATH) {
            let v = kick(g, s.zw, clock.step_lo, clock.step_hi);
            if (any(v != s.zw)) {
                state[g] = vec4<f32>(s.xy, v);
            }
        }
        let c = cell_of(r, s.xy);
        let k = atomicAdd(&counts[c], 1u);
        if (k < params.cap) {
            slots[c * params.cap + k] = g;
        } else {
            atomicAdd(&clock.overflow, 1u);
        }
        info[g] = c;
    }
    if (BATH) {
        acc_flush(lid, r);
    }
}
