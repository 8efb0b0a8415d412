// Contact search, round 1, one invocation per grain (includes common,
// contacts): the earliest contact of each grain in the step, with a grain
// of the 3×3 neighbouring cells or an intruder, every line starting at the
// step's start (local time 0), read from the state itself. Ties go to the
// lower partner id. Writes (time bits, partner) or (h, NO_PARTNER). The
// first invocation advances the step counter, so the kicks that the finish
// kernel draws for the next step see that step's number.

@group(0) @binding(4) var<storage, read> state: array<vec4<f32>>;
@group(0) @binding(7) var<storage, read> counts: array<u32>;
@group(0) @binding(11) var<storage, read> slots: array<u32>;
@group(0) @binding(14) var<storage, read_write> earliest: array<vec2<u32>>;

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
    if (g == 0u) {
        clock.step_lo = clock.step_lo + 1u;
        if (clock.step_lo == 0u) {
            clock.step_hi = clock.step_hi + 1u;
        }
    }
    let h = stepu.h;
    let me = state[g];
    var best_t = h;
    var best = NO_PARTNER;
    let cc = cell_coords(me.xy);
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
                let tc = pair_time(g, me, 0.0, j, state[j], 0.0, h);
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
    earliest[g] = intruder_contacts(me, 0.0, h, vec2<u32>(bitcast<u32>(best_t), best));
}
