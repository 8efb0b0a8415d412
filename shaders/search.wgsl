// Contact search, one invocation per grain (includes common, contacts): the
// earliest contact of each grain in the rest of the step, with a grain of
// the 3×3 neighbouring cells or an intruder. A pair is computed in index
// order (a < b), from the later of the two local times, so both grains find
// bit-identical times. Ties go to the lower partner id (intruder k has id
// WALL_FLAG | k). Writes (time bits, partner) or (h, NO_PARTNER).

@group(0) @binding(1) var<uniform> stepu: StepUniform;
@group(0) @binding(3) var<uniform> walls: Walls;
@group(0) @binding(4) var<storage, read> state: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read> traj: array<vec4<f32>>;
@group(0) @binding(8) var<storage, read> local_start: array<u32>;
@group(0) @binding(9) var<storage, read> lens: array<u32>;
@group(0) @binding(10) var<storage, read> block_off: array<u32>;
@group(0) @binding(11) var<storage, read> sorted: array<u32>;
@group(0) @binding(13) var<storage, read> tloc: array<f32>;
@group(0) @binding(14) var<storage, read_write> earliest: array<vec2<u32>>;

@compute @workgroup_size(GRAIN_WG)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let i = wid.x * GRAIN_WG + lid;
    let r = wid.y;
    if (i >= params.grains) {
        return;
    }
    let g = r * params.grains + i;
    let h = stepu.h;
    let me = traj[g];
    let ti = tloc[g];
    var best_t = h;
    var best = NO_PARTNER;
    // Neighbour cells from the start-of-step position (the cell list's).
    let cc = cell_coords(state[g].xy);
    for (var oy = 0u; oy < 3u; oy++) {
        let cy = (cc.y + params.ny + oy - 1u) % params.ny;
        for (var ox = 0u; ox < 3u; ox++) {
            let cx = (cc.x + params.nx + ox - 1u) % params.nx;
            let c = r * params.cells + cy * params.nx + cx;
            let begin = local_start[c] + block_off[c / CELL_WG];
            let end = begin + lens[c];
            for (var k = begin; k < end; k++) {
                let j = sorted[k];
                if (j == g) {
                    continue;
                }
                let other = traj[j];
                let first = g < j;
                let a = select(other, me, first);
                let b = select(me, other, first);
                let t0 = max(ti, tloc[j]);
                let vv = a.zw - b.zw;
                let rr = min_image(a.xy - b.xy) + vv * t0;
                let tau = contact_time(rr, vv, 1.0, h - t0);
                if (tau < 0.0) {
                    continue;
                }
                let tc = t0 + tau;
                if (tc < best_t || (tc == best_t && j < best)) {
                    best_t = tc;
                    best = j;
                }
            }
        }
    }
    for (var m = 0u; m < INTRUDERS; m++) {
        let w = walls.w[m];
        let rr = min_image(me.xy - w.xy) + me.zw * ti;
        let tau = contact_time(rr, me.zw, w.w, h - ti);
        if (tau < 0.0) {
            continue;
        }
        let tc = ti + tau;
        if (tc < best_t || (tc == best_t && (WALL_FLAG | m) < best)) {
            best_t = tc;
            best = WALL_FLAG | m;
        }
    }
    earliest[g] = vec2<u32>(bitcast<u32>(best_t), best);
}
