// Cell list, pass 4a of 4: each grain takes a slot of its cell by counting
// the cell's count back down to zero. The order within a cell depends on
// scheduling; the sort pass makes it deterministic.

@group(0) @binding(4) var<storage, read> state: array<vec4<f32>>;
@group(0) @binding(7) var<storage, read_write> counts: array<atomic<u32>>;
@group(0) @binding(8) var<storage, read> local_start: array<u32>;
@group(0) @binding(10) var<storage, read> block_off: array<u32>;
@group(0) @binding(11) var<storage, read_write> sorted: array<u32>;

@compute @workgroup_size(GRAIN_WG)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let i = wid.x * GRAIN_WG + lid;
    let r = wid.y;
    if (i < params.grains) {
        let g = r * params.grains + i;
        let cc = cell_coords(state[g].xy);
        let c = r * params.cells + cc.y * params.nx + cc.x;
        let old = atomicSub(&counts[c], 1u);
        sorted[local_start[c] + block_off[c / CELL_WG] + old - 1u] = g;
    }
}
