// Contact helpers shared by the search and resolve kernels. Within a step a
// grain moves on the line x(t) = p + v t (p = x0 − Σ Δv·t_contact after its
// contacts), valid from its local time t_loc (its last contact).

override INTRUDERS: u32 = 0u;
override ELASTIC: bool = false;

const NO_PARTNER: u32 = 0xFFFFFFFFu;
const INTRUDER_FLAG: u32 = 0x80000000u;

// Time τ in [0, limit) after which separation r with relative velocity v
// reaches sqrt(sigma2) while approaching, or -1 (the cancellation-free root
// of src/physics/contact.rs). Overlapping and approaching: τ = 0.
fn contact_time(r: vec2<f32>, v: vec2<f32>, sigma2: f32, limit: f32) -> f32 {
    let b = dot(r, v);
    if (b >= 0.0) {
        return -1.0;
    }
    let c = dot(r, r) - sigma2;
    if (c <= 0.0) {
        return 0.0;
    }
    let disc = b * b - dot(v, v) * c;
    if (disc <= 0.0) {
        return -1.0;
    }
    let t = c / (-b + sqrt(disc));
    if (t >= limit) {
        return -1.0;
    }
    return t;
}

// Effective restitution (x) and whether the collapse guard acted (y), as
// src/physics/contact.rs.
fn restitution(speed: f32) -> vec2<f32> {
    if (!ELASTIC && speed < params.collapse) {
        return vec2<f32>(1.0, 1.0);
    }
    return vec2<f32>(params.alpha, 0.0);
}

// Contact time in the step of grains g (line me, local time ti) and j (line
// other, local time tj), or -1. The pair is computed in index order (a < b)
// from the later of the two local times, so both grains find bit-identical
// times.
fn pair_time(g: u32, me: vec4<f32>, ti: f32, j: u32, other: vec4<f32>, tj: f32, h: f32) -> f32 {
    let first = g < j;
    let a = select(other, me, first);
    let b = select(me, other, first);
    let t0 = max(ti, tj);
    let vv = a.zw - b.zw;
    let rr = min_image(a.xy - b.xy) + vv * t0;
    let tau = contact_time(rr, vv, 1.0, h - t0);
    if (tau < 0.0) {
        return -1.0;
    }
    return t0 + tau;
}

// Earliest intruder contact of a grain (line me, local time ti) that beats
// (best_t, best): returns the new (time bits, partner). Ties go to the
// lower partner id (intruder k has id INTRUDER_FLAG | k).
fn intruder_contacts(me: vec4<f32>, ti: f32, h: f32, best_in: vec2<u32>) -> vec2<u32> {
    var best_t = bitcast<f32>(best_in.x);
    var best = best_in.y;
    for (var m = 0u; m < INTRUDERS; m++) {
        let w = intruder_discs.w[m];
        let rr = min_image(me.xy - w.xy) + me.zw * ti;
        let tau = contact_time(rr, me.zw, w.w, h - ti);
        if (tau < 0.0) {
            continue;
        }
        let tc = ti + tau;
        if (tc < best_t || (tc == best_t && (INTRUDER_FLAG | m) < best)) {
            best_t = tc;
            best = INTRUDER_FLAG | m;
        }
    }
    return vec2<u32>(bitcast<u32>(best_t), best);
}

// What a contact made of a grain: its new line, and whether the contact
// happened (the pair approached), which moves the grain's local time to the
// contact's.
struct Collision {
    line: vec4<f32>,
    hit: bool,
}

// The contact of grain g (line me) with its earliest partner e = (time
// bits, partner), when the contact is to be made (an intruder, or a partner
// j whose own earliest partner is g, given as mutual with j's line other):
// the exact inelastic rule at the contact normal. Returns the new line
// (p − Δv·t_c, v + Δv), or me and no hit when the pair does not approach,
// and adds counts, virial, g_n², dissipation and its share of ∫E dt (the
// energy lost was there from the step's start to t_c) to the workgroup's
// sums; a pair's sums are added by its lower-index grain. A pair's impulse
// is computed in index order, so both grains get bit-identical opposite
// impulses.
fn collide(g: u32, me: vec4<f32>, e: vec2<u32>, other: vec4<f32>) -> Collision {
    var out = Collision(me, false);
    let tc = bitcast<f32>(e.x);
    if ((e.y & INTRUDER_FLAG) != 0u) {
        let m = e.y & 0xFFu;
        let w = intruder_discs.w[m];
        let rc = min_image(me.xy - w.xy) + me.zw * tc;
        let n = rc / length(rc);
        let vn = dot(me.zw, n);
        if (vn < 0.0) {
            let f = restitution(-vn);
            let imp = (-(1.0 + f.x) * vn) * n;
            out = Collision(vec4<f32>(me.xy - imp * tc, me.zw + imp), true);
            acc_count(Q_INTRUDER_HITS, 1u);
            acc_fixed(Q_MOMENTUM + 2u * m, -imp.x);
            acc_fixed(Q_MOMENTUM + 2u * m + 1u, -imp.y);
            if (!ELASTIC) {
                let lost = 0.5 * (1.0 - f.x * f.x) * vn * vn;
                acc_fixed(Q_DISSIPATED, lost);
                acc_fixed(Q_KE_INTEGRAL, lost * tc);
                acc_count(Q_GUARDED, u32(f.y));
            }
        }
    } else {
        let j = e.y;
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
            out = Collision(vec4<f32>(me.xy - imp * tc, me.zw + imp), true);
            if (first) {
                acc_count(Q_COLLISIONS, 1u);
                acc_fixed(Q_VIRIAL, dist * jn);
                acc_fixed(Q_NORMAL_SPEED2, vn * vn);
                if (!ELASTIC) {
                    let lost = 0.25 * (1.0 - f.x * f.x) * vn * vn;
                    acc_fixed(Q_DISSIPATED, lost);
                    acc_fixed(Q_KE_INTEGRAL, lost * tc);
                    acc_count(Q_GUARDED, u32(f.y));
                    acc_fixed(Q_GUARDED_SPEED2, f.y * vn * vn);
                }
            }
        }
    }
    return out;
}
