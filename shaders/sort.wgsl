// Cell list, pass 4b of 4: insertion sort of each cell's members by grain
// index (cells hold a few grains), so the same seed gives the same bits.

@group(0) @binding(8) var<storage, read> local_start: array<u32>;
@group(0) @binding(9) var<storage, read> lens: array<u32>;
@group(0) @binding(10) var<storage, read> block_off: array<u32>;
@group(0) @binding(11) var<storage, read_write> sorted: array<u32>;

@compute @workgroup_size(CELL_WG)
fn main(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let c = linear_workgroup(wid, nwg) * CELL_WG + lid;
    if (c >= params.total_cells) {
        return;
    }
    let begin = local_start[c] + block_off[c / CELL_WG];
    let end = begin + lens[c];
    for (var k = begin + 1u; k < end; k++) {
        let v = sorted[k];
        var m = k;
        while (m > begin && sorted[m - 1u] > v) {
            sorted[m] = sorted[m - 1u];
            m = m - 1u;
        }
        sorted[m] = v;
    }
}
