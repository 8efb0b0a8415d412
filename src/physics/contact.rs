//! The contact rule of smooth inelastic hard disks (docs/model.md) and the exact
//! contact time of two disks in free flight. Units: d = m = 1.

use super::Vec2;

/// Effective restitution of a contact: α, unless the relative normal speed
/// is below `collapse_speed`, where the contact is elastic. This is the
/// guard against inelastic collapse (in the spirit of the TC model, Luding
/// and McNamara, Granular Matter 1, 113 (1998)): an infinite sequence of
/// ever slower collisions cannot form because slow ones lose no energy.
#[inline]
pub fn effective_restitution(alpha: f64, normal_speed: f64, collapse_speed: f64) -> (f64, bool) {
    if alpha < 1.0 && normal_speed < collapse_speed {
        (1.0, true)
    } else {
        (alpha, false)
    }
}

/// Outcome of one contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// Impulse on grain i (its momentum change); grain j receives −impulse.
    pub impulse: Vec2,
    /// Kinetic energy lost.
    pub dissipated: f64,
    /// Whether the collapse guard made this contact elastic.
    pub guarded: bool,
}

/// Grain–grain contact of equal masses. `n` is the unit vector from j to i
/// at contact, `vi`, `vj` the velocities. The relative normal velocity
/// reverses and is scaled by α; momentum is conserved; tangential velocity
/// is untouched. Returns `None` if the pair is not approaching.
#[inline]
pub fn grain_grain(
    vi: Vec2,
    vj: Vec2,
    n: Vec2,
    alpha: f64,
    collapse_speed: f64,
) -> Option<Contact> {
    let vn = (vi - vj).dot(n); // < 0 when approaching
    if vn >= 0.0 {
        return None;
    }
    let (a, guarded) = effective_restitution(alpha, -vn, collapse_speed);
    // Reduced mass 1/2: Δp_i = −(1 + α) vn / 2 · n.
    let j = -0.5 * (1.0 + a) * vn;
    Some(Contact {
        impulse: n * j,
        // ΔE = (1 − α²) μ vn² / 2 with μ = 1/2.
        dissipated: 0.25 * (1.0 - a * a) * vn * vn,
        guarded,
    })
}

/// Grain–intruder contact: an immobile wall of infinite mass. `n` points
/// from the intruder's centre to the grain. The intruder receives −impulse.
#[inline]
pub fn grain_intruder(v: Vec2, n: Vec2, alpha: f64, collapse_speed: f64) -> Option<Contact> {
    let vn = v.dot(n);
    if vn >= 0.0 {
        return None;
    }
    let (a, guarded) = effective_restitution(alpha, -vn, collapse_speed);
    let j = -(1.0 + a) * vn;
    Some(Contact {
        impulse: n * j,
        dissipated: 0.5 * (1.0 - a * a) * vn * vn,
        guarded,
    })
}

/// Time until two disks in free flight with relative position `r` = ri − rj
/// and relative velocity `v` = vi − vj reach centre distance `sigma`, or
/// `None` if they never do while approaching. Uses the cancellation-free
/// root t = c / (−b + √(b² − v²c)) with b = r·v, c = r² − σ². A pair that
/// already overlaps by rounding (c ≤ 0) and approaches collides at once, so
/// it can neither tunnel nor loop: after the contact it recedes (b > 0).
#[inline]
pub fn contact_time(r: Vec2, v: Vec2, sigma: f64) -> Option<f64> {
    let b = r.dot(v);
    if b >= 0.0 {
        return None;
    }
    let c = r.norm2() - sigma * sigma;
    if c <= 0.0 {
        return Some(0.0);
    }
    let v2 = v.norm2();
    let disc = b * b - v2 * c;
    if disc <= 0.0 {
        return None;
    }
    Some(c / (-b + disc.sqrt()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn head_on_elastic_swaps_velocities() {
        let c = grain_grain(
            Vec2::new(-1.0, 0.0),
            Vec2::new(1.0, 0.0),
            Vec2::new(1.0, 0.0),
            1.0,
            0.0,
        )
        .unwrap();
        assert!((c.impulse.x - 2.0).abs() < 1e-15 && c.dissipated == 0.0);
    }

    /// The rule of docs/model.md on an oblique pair: the relative normal
    /// velocity reverses and shrinks by α, the tangential one is kept, the
    /// impulse is along n (so the pair's momentum, which i gains and j
    /// loses, is conserved by construction), and the kinetic energy the
    /// velocities lose is the reported dissipation (1 − α²)/4 g_n².
    #[test]
    fn inelastic_contact_scales_the_normal_speed_keeps_the_tangential_and_books_its_loss() {
        let (vi, vj) = (Vec2::new(0.3, -1.2), Vec2::new(-0.7, 0.4));
        let n = Vec2::new(-0.6, 0.8);
        let t = Vec2::new(0.8, 0.6);
        let c = grain_grain(vi, vj, n, 0.8, 0.0).unwrap();
        let (vi2, vj2) = (vi + c.impulse, vj - c.impulse);
        let before = (vi - vj).dot(n);
        let after = (vi2 - vj2).dot(n);
        assert!((after + 0.8 * before).abs() < 1e-14);
        assert!(((vi2 - vj2).dot(t) - (vi - vj).dot(t)).abs() < 1e-14);
        assert!(c.impulse.dot(t).abs() < 1e-15);
        let de = 0.5 * (vi.norm2() + vj.norm2() - vi2.norm2() - vj2.norm2());
        assert!((de - c.dissipated).abs() < 1e-14);
        assert!((c.dissipated - 0.25 * (1.0 - 0.64) * before * before).abs() < 1e-15);
    }

    /// The collapse guard: a head-on pair approaching below the guard speed
    /// keeps its kinetic energy exactly (the velocities swap) and is marked
    /// guarded; one above it loses (1 − α²)/4 m g_n², both measured from
    /// the velocities before and after; a wall contact likewise, with
    /// (1 − α²)/2 m v_n².
    #[test]
    fn guard_keeps_slow_contacts_elastic_and_fast_ones_lose_the_rule() {
        let (alpha, u) = (0.5, 0.2);
        let n = Vec2::new(1.0, 0.0);
        let energy = |a: Vec2, b: Vec2| 0.5 * (a.norm2() + b.norm2());
        for (g, guarded) in [(0.19, true), (0.21, false), (3.0, false)] {
            let (vi, vj) = (Vec2::new(-0.5 * g, 0.1), Vec2::new(0.5 * g, 0.1));
            let c = grain_grain(vi, vj, n, alpha, u).unwrap();
            let (vi2, vj2) = (vi + c.impulse, vj - c.impulse);
            let lost = energy(vi, vj) - energy(vi2, vj2);
            assert_eq!(c.guarded, guarded, "g = {g}");
            if guarded {
                assert_eq!(lost, 0.0, "g = {g}");
                assert_eq!((vi2, vj2), (vj, vi));
            } else {
                let rule = 0.25 * (1.0 - alpha * alpha) * g * g;
                assert!(
                    (lost - rule).abs() < 1e-15 * (1.0 + rule),
                    "g = {g}: {lost} vs {rule}"
                );
            }
            let w = grain_intruder(Vec2::new(-g, 0.3), n, alpha, u).unwrap();
            let v2 = Vec2::new(-g, 0.3) + w.impulse;
            let lost = 0.5 * (g * g + 0.09 - v2.norm2());
            assert_eq!(w.guarded, guarded);
            let rule = if guarded {
                0.0
            } else {
                0.5 * (1.0 - alpha * alpha) * g * g
            };
            assert!((lost - rule).abs() < 1e-15 * (1.0 + rule), "wall, g = {g}");
        }
    }

    #[test]
    fn contact_time_hits_distance_sigma() {
        let r = Vec2::new(3.0, 0.5);
        let v = Vec2::new(-1.0, 0.1);
        let t = contact_time(r, v, 1.0).unwrap();
        let rt = r + v * t;
        assert!((rt.norm2().sqrt() - 1.0).abs() < 1e-14);
    }
}
