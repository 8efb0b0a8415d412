// Cell list, pass 3 of 4: exclusive prefix sum of the block totals in one
// workgroup; each invocation scans a contiguous run of blocks sequentially.
// A cell's first slot is then local_start[c] + block_off[c / CELL_WG].

@group(0) @binding(10) var<storage, read_write> block_off: array<u32>;

var<workgroup> tmp: array<u32, CELL_WG>;

@compute @workgroup_size(CELL_WG)
fn main(@builtin(local_invocation_index) lid: u32) {
    let nb = params.blocks;
    let per = (nb + CELL_WG - 1u) / CELL_WG;
    let lo = min(lid * per, nb);
    let hi = min(lo + per, nb);
    var s = 0u;
    for (var k = lo; k < hi; k++) {
        s = s + block_off[k];
    }
    tmp[lid] = s;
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
    var run = tmp[lid] - s;
    for (var k = lo; k < hi; k++) {
        let v = block_off[k];
        block_off[k] = run;
        run = run + v;
    }
}
