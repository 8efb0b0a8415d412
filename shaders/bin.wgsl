// Cell list, pass 1 of 4: count the grains of each cell (atomics). Cells of
// replica r are numbered r·C + cy·nx + cx. The counts return to zero in the
// scatter pass, so they need no clearing. Also starts the step's
// trajectories: traj = (x, v) with local time 0.

@group(0) @binding(4) var<storage, read> state: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read_write> traj: array<vec4<f32>>;
@group(0) @binding(7) var<storage, read_write> counts: array<atomic<u32>>;
@group(0) @binding(13) var<storage, read_write> tloc: array<f32>;

@compute @workgroup_size(GRAIN_WG)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let i = wid.x * GRAIN_WG + lid;
    let r = wid.y;
    if (i < params.grains) {
        let g = r * params.grains + i;
        let s = state[g];
        traj[g] = s;
        tloc[g] = 0.0;
        let c = cell_coords(s.xy);
        atomicAdd(&counts[r * params.cells + c.y * params.nx + c.x], 1u);
    }
}
