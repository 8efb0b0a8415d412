// Contact resolution, one invocation per grain (includes common, accum,
// contacts): a grain whose earliest contact is an intruder, or a grain
// whose earliest partner has it as earliest partner too (mutual), collides
// at that time with the exact inelastic rule at the contact normal; its
// line becomes p' = p − Δv·t_c, v' = v + Δv and its local time t_c. A pair's
// impulse is computed in index order, so both grains get bit-identical
// opposite impulses. Counts, virial, g_n² and dissipation of a pair are
// added by its lower-index grain. The energy a contact dissipates was there
// from the step's start to the contact, so lost·t_c is added to ∫E dt, which the
// finish kernel completes with the end-of-step energy times h: ∫E dt is
// then exact for a step whose kicks come at its start. Reads traj, writes traj_out (no grain reads
// another's output in the same pass).

@group(0) @binding(3) var<uniform> walls: Walls;
@group(0) @binding(5) var<storage, read> traj: array<vec4<f32>>;
@group(0) @binding(6) var<storage, read_write> traj_out: array<vec4<f32>>;
@group(0) @binding(13) var<storage, read_write> tloc: array<f32>;
@group(0) @binding(14) var<storage, read> earliest: array<vec2<u32>>;

@compute @workgroup_size(GRAIN_WG)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let i = wid.x * GRAIN_WG + lid;
    let r = wid.y;
    if (i < params.grains) {
        let g = r * params.grains + i;
        let me = traj[g];
        var out = me;
        let e = earliest[g];
        let tc = bitcast<f32>(e.x);
        if (e.y != NO_PARTNER && (e.y & WALL_FLAG) != 0u) {
            let m = e.y & 0xFFu;
            let w = walls.w[m];
            let rc = min_image(me.xy - w.xy) + me.zw * tc;
            let n = rc / length(rc);
            let vn = dot(me.zw, n);
            if (vn < 0.0) {
                let f = restitution(-vn);
                let imp = (-(1.0 + f.x) * vn) * n;
                out = vec4<f32>(me.xy - imp * tc, me.zw + imp);
                tloc[g] = tc;
                acc_count(Q_WALL_HITS, 1u);
                acc_fixed(Q_MOMENTUM + 2u * m, -imp.x);
                acc_fixed(Q_MOMENTUM + 2u * m + 1u, -imp.y);
                if (!ELASTIC) {
                    let lost = 0.5 * (1.0 - f.x * f.x) * vn * vn;
                    acc_fixed(Q_DISSIPATED, lost);
                    acc_fixed(Q_KE_INTEGRAL, lost * tc);
                    acc_count(Q_GUARDED, u32(f.y));
                }
            }
        } else if (e.y != NO_PARTNER && earliest[e.y].y == g) {
            let j = e.y;
            let other = traj[j];
            let first = g < j;
            let a = select(other, me, first);
            let b = select(me, other, first);
            let vv = a.zw - b.zw;
            let rc = min_image(a.xy - b.xy) + vv * tc;
            let dist = length(rc);
            let n = rc / dist;
            let vn = dot(vv, n);
            if (vn < 0.0) {
                let f = restitution(-vn);
                // Reduced mass 1/2: Δp_a = −(1 + α) vn / 2 · n.
                let jn = -0.5 * (1.0 + f.x) * vn;
                let imp = select(-jn, jn, first) * n;
                out = vec4<f32>(me.xy - imp * tc, me.zw + imp);
                tloc[g] = tc;
                if (first) {
                    acc_count(Q_COLLISIONS, 1u);
                    acc_fixed(Q_VIRIAL, dist * jn);
                    acc_fixed(Q_NORMAL_SPEED2, vn * vn);
                    if (!ELASTIC) {
                        let lost = 0.25 * (1.0 - f.x * f.x) * vn * vn;
                        acc_fixed(Q_DISSIPATED, lost);
                        acc_fixed(Q_KE_INTEGRAL, lost * tc);
                        acc_count(Q_GUARDED, u32(f.y));
                    }
                }
            }
        }
        traj_out[g] = out;
    }
    acc_flush(lid, r);
}
