// Contact search, round 2, one invocation per grain (includes common,
// contacts): the earliest contact of each grain in the rest of the step,
// from the lines after round 1 (a grain's state, or its new line and local
// time if the MOVED flag of its info word is set). A grain that did not
// move, none of whose 3×3 neighbouring cells holds a grain that moved
// (`dirty`), would find what round 1 found from the same lines: it keeps
// its earliest contact and returns after reading nine flags. Otherwise as
// round 1, each pair from the later of its two local times.

@group(0) @binding(4) var<storage, read> state: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read> traj: array<vec4<f32>>;
@group(0) @binding(7) var<storage, read> counts: array<u32>;
@group(0) @binding(11) var<storage, read> slots: array<u32>;
@group(0) @binding(13) var<storage, read> tloc: array<f32>;
@group(0) @binding(14) var<storage, read_write> earliest: array<vec2<u32>>;
@group(0) @binding(15) var<storage, read> info: array<u32>;
@group(0) @binding(17) var<storage, read> dirty: array<u32>;

@compute @workgroup_size(GRAIN_WG)
fn main(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = item_index(wid, nwg, lid);
    let r = wid.z;
    if (i >= params.grains) {
        return;
    }
    let g = r * params.grains + i;
    let inf = info[g];
    let local = (inf & ~MOVED) - r * params.cells;
    let cc = vec2<u32>(local % params.nx, local / params.nx);
    var near = (inf & MOVED) != 0u;
    for (var oy = 0u; oy < 3u; oy++) {
        let cy = (cc.y + params.ny + oy - 1u) % params.ny;
        for (var ox = 0u; ox < 3u; ox++) {
            let cx = (cc.x + params.nx + ox - 1u) % params.nx;
            near = near || dirty[r * params.cells + cy * params.nx + cx] != 0u;
        }
    }
    if (!near) {
        return;
    }
    let h = stepu.h;
    var me = state[g];
    var ti = 0.0;
    if ((inf & MOVED) != 0u) {
        me = traj[g];
        ti = tloc[g];
    }
    var best_t = h;
    var best = NO_PARTNER;
    for (var oy = 0u; oy < 3u; oy++) {
        let cy = (cc.y + params.ny + oy - 1u) % params.ny;
        for (var ox = 0u; ox < 3u; ox++) {
            let cx = (cc.x + params.nx + ox - 1u) % params.nx;
            let c = r * params.cells + cy * params.nx + cx;
            let n = min(counts[c], params.cap);
            for (var k = 0u; k < n; k++) {
                let j = slots[c * params.cap + k];
                if (j == g) {
                    continue;
                }
                var other: vec4<f32>;
                var tj = 0.0;
                if ((info[j] & MOVED) != 0u) {
                    other = traj[j];
                    tj = tloc[j];
                } else {
                    other = state[j];
                }
                let tc = pair_time(g, me, ti, j, other, tj, h);
                if (tc < 0.0) {
                    continue;
                }
                if (tc < best_t || (tc == best_t && j < best)) {
                    best_t = tc;
                    best = j;
                }
            }
        }
    }
    earliest[g] = intruder_contacts(me, ti, h, vec2<u32>(bitcast<u32>(best_t), best));
}
