// Contact helpers shared by the search and resolve kernels. Within a step a
// grain moves on the line x(t) = p + v t (p = x0 − Σ Δv·t_contact after its
// contacts), valid from its local time t_loc (its last contact).

override INTRUDERS: u32 = 0u;
override ELASTIC: bool = false;

const NO_PARTNER: u32 = 0xFFFFFFFFu;
const WALL_FLAG: u32 = 0x80000000u;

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
