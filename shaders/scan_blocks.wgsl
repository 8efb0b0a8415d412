// Cell list, pass 2 of 4: exclusive prefix sum of the counts within blocks of
// CELL_WG cells (Hillis–Steele in shared memory), each block's total to
// block_off, and a copy of each count (the scatter pass consumes them).

@group(0) @binding(7) var<storage, read> counts: array<u32>;
@group(0) @binding(8) var<storage, read_write> local_start: array<u32>;
@group(0) @binding(9) var<storage, read_write> lens: array<u32>;
@group(0) @binding(10) var<storage, read_write> block_off: array<u32>;

var<workgroup> tmp: array<u32, CELL_WG>;

@compute @workgroup_size(CELL_WG)
fn main(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let b = linear_workgroup(wid, nwg);
    let c = b * CELL_WG + lid;
    var n = 0u;
    if (c < params.total_cells) {
        n = counts[c];
    }
    tmp[lid] = n;
    workgroupBarrier();
    for (var off = 1u; off < CELL_WG; off = off * 2u) {
        var v = 0u;
        if (lid >= off) {
            v = tmp[lid - off];
        }
        workgroupBarrier();
        tmp[lid] = tmp[lid] + v;
        workgroupBarrier();
    }
    if (c < params.total_cells) {
        local_start[c] = tmp[lid] - n;
        lens[c] = n;
    }
    if (lid == CELL_WG - 1u && b < params.blocks) {
        block_off[b] = tmp[lid];
    }
}
