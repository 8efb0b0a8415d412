//! The box, the intruders and the grains (`[box]`, `[intruders]`,
//! `[grains]`): the geometry, in d.

use super::*;

// ---------------------------------------------------------------- [box]

/// The box (d), and the key that set it.
pub(super) struct BoxDims {
    pub(super) lx: f64,
    pub(super) ly: f64,
    /// `box.size` or `box.lx`: named when the box is too large.
    pub(super) key: &'static str,
}

pub(super) fn resolve_box(b: &BoxSection) -> Result<BoxDims> {
    let side = |key: &str, v: Option<f64>| {
        let x = positive(key, v, "d")?;
        if x <= MAX_SIDE {
            Ok(x)
        } else {
            Err(Error::input(
                key,
                format!(
                    "must be at most {MAX_SIDE:.4e} d (beyond, the f64 spacing of positions \
                     exceeds {POSITION_RESOLUTION:e} d), got {}",
                    Num(x)
                ),
            ))
        }
    };
    match (b.size, b.lx, b.ly) {
        (Some(_), Some(_), _) | (Some(_), _, Some(_)) => Err(Error::input(
            "box.size",
            "sets both sides; give either box.size or box.lx and box.ly",
        )),
        (Some(s), None, None) => {
            let s = side("box.size", Some(s))?;
            Ok(BoxDims {
                lx: s,
                ly: s,
                key: "box.size",
            })
        }
        (None, lx, ly) => Ok(BoxDims {
            lx: side("box.lx", lx)?,
            ly: side("box.ly", ly)?,
            key: "box.lx",
        }),
    }
}

impl BoxDims {
    pub(super) fn section(&self) -> BoxSection {
        BoxSection {
            lx: Some(self.lx),
            ly: Some(self.ly),
            size: None,
        }
    }
}

// ---------------------------------------------------------------- [intruders]

pub(super) fn resolve_intruders(
    sec: Option<&IntrudersSection>,
    lx: f64,
    ly: f64,
) -> Result<Vec<Intruder>> {
    let Some(sec) = sec else {
        return Ok(Vec::new());
    };
    let list = match (&sec.list, sec.diameter, sec.separation) {
        (Some(_), Some(_), _) | (Some(_), _, Some(_)) => {
            return Err(Error::input(
                "intruders.list",
                "give either intruders.list or intruders.diameter with intruders.separation",
            ));
        }
        (Some(list), None, None) => intruder_list(list, lx, ly)?,
        (None, dia, sep) => intruder_pair(dia, sep, lx, ly)?,
    };
    check_intruders_fit(&list, lx, ly)?;
    Ok(list)
}

/// `intruders.list`: each centre inside the box, each diameter > 0.
pub(super) fn intruder_list(list: &[IntruderEntry], lx: f64, ly: f64) -> Result<Vec<Intruder>> {
    for (k, i) in list.iter().enumerate() {
        let key = format!("intruders.list[{k}]");
        let inside = format!("in [0, {lx}) × [0, {ly}) d");
        finite(&format!("{key}.x"), i.x, &inside)?;
        finite(&format!("{key}.y"), i.y, &inside)?;
        if !(i.x >= 0.0 && i.x < lx && i.y >= 0.0 && i.y < ly) {
            // The coordinate out of the box names the key (x first).
            let axis = if i.x >= 0.0 && i.x < lx { "y" } else { "x" };
            return Err(Error::input(
                format!("{key}.{axis}"),
                format!("centre ({}, {}) must lie {inside}", Num(i.x), Num(i.y)),
            ));
        }
        positive(&format!("{key}.diameter"), Some(i.diameter), "d")?;
    }
    Ok(list
        .iter()
        .map(|i| Intruder {
            x: i.x,
            y: i.y,
            diameter: i.diameter,
        })
        .collect())
}

/// `intruders.diameter` and `intruders.separation`: a symmetric pair on the
/// horizontal line through the box centre.
pub(super) fn intruder_pair(
    dia: Option<f64>,
    sep: Option<f64>,
    lx: f64,
    ly: f64,
) -> Result<Vec<Intruder>> {
    let d = positive("intruders.diameter", dia, "d")?;
    if 2.0 * d >= lx || d + 1.0 >= ly {
        return Err(Error::input(
            "intruders.diameter",
            format!(
                "must be < min(Lx/2, Ly − d) = {} d so that the pair fits the box, got {}",
                (0.5 * lx).min(ly - 1.0),
                Num(d)
            ),
        ));
    }
    let r = positive("intruders.separation", sep, "d")?;
    if r <= d || lx - r <= d {
        return Err(Error::input(
            "intruders.separation",
            format!(
                "must be in ({d}, {}) d so the intruders (D = {d}) overlap neither each other nor their periodic images in Lx = {lx}, got {}",
                lx - d,
                Num(r),
                d = Num(d)
            ),
        ));
    }
    Ok(vec![
        Intruder {
            x: 0.5 * (lx - r),
            y: 0.5 * ly,
            diameter: d,
        },
        Intruder {
            x: 0.5 * (lx + r),
            y: 0.5 * ly,
            diameter: d,
        },
    ])
}

/// Each intruder narrower than the box less a grain, and no two overlapping
/// (periodic images included).
pub(super) fn check_intruders_fit(list: &[Intruder], lx: f64, ly: f64) -> Result<()> {
    for (k, a) in list.iter().enumerate() {
        // An intruder wider than the box would overlap its own image, and a
        // grain must be able to pass beside it.
        if a.diameter + 1.0 >= lx.min(ly) {
            return Err(Error::input(
                "intruders.diameter",
                format!(
                    "must be < min(Lx, Ly) − d = {} d, got {}",
                    lx.min(ly) - 1.0,
                    Num(a.diameter)
                ),
            ));
        }
        for (j, b) in list.iter().enumerate().skip(k + 1) {
            let dx = min_image_x(a.x - b.x, lx);
            let dy = min_image_x(a.y - b.y, ly);
            if (dx * dx + dy * dy).sqrt() <= 0.5 * (a.diameter + b.diameter) {
                return Err(Error::input(
                    "intruders.list",
                    format!("intruders {k} and {j} overlap (periodic box {lx} × {ly} d)"),
                ));
            }
        }
    }
    Ok(())
}

/// `intruders.restitution`: in (0, 1], and only with intruders; `None`
/// when absent (the grains' restitution applies).
pub(super) fn resolve_intruder_restitution(
    section: Option<&IntrudersSection>,
    intruders: &[Intruder],
) -> Result<Option<f64>> {
    let Some(a) = section.and_then(|s| s.restitution) else {
        return Ok(None);
    };
    let key = "intruders.restitution";
    if !(a.is_finite() && a > 0.0 && a <= 1.0) {
        return Err(Error::input(
            key,
            format!("must be in (0, 1], got {}", Num(a)),
        ));
    }
    if intruders.is_empty() {
        return Err(Error::input(key, "given, but the scene has no intruders"));
    }
    Ok(Some(a))
}

/// The intruders as an explicit list (none: no section), with their own
/// restitution when one was given.
pub(super) fn intruders_section(
    intruders: &[Intruder],
    restitution: Option<f64>,
) -> Option<IntrudersSection> {
    (!intruders.is_empty()).then(|| IntrudersSection {
        restitution,
        diameter: None,
        separation: None,
        list: Some(
            intruders
                .iter()
                .map(|i| IntruderEntry {
                    x: i.x,
                    y: i.y,
                    diameter: i.diameter,
                })
                .collect(),
        ),
    })
}

// ---------------------------------------------------------------- [grains]

/// The grains: their count and number density over the free area (d⁻²).
pub(super) struct Grains {
    pub(super) count: usize,
    pub(super) density: f64,
    /// The key that set the count (see [`Scene::grains_key`]).
    pub(super) key: &'static str,
}

pub(super) fn resolve_grains(
    g: &GrainsSection,
    bx: &BoxDims,
    intruders: &[Intruder],
) -> Result<Grains> {
    let free = free_area(bx.lx, bx.ly, intruders);
    let covered = bx.lx * bx.ly - free;
    let (count, key) = match (g.count, g.density) {
        (Some(c), _) => {
            let n = c as f64 / free;
            // Also refuses a density of 0 or NaN from a box too large to
            // have an area.
            if !(n > 0.0 && n <= MAX_DENSITY) {
                return Err(Error::input(
                    "grains.count",
                    format!(
                        "must give a density in (0, {MAX_DENSITY}] d⁻² over the free area {free:.1} d², got {c} ({n:.3} d⁻²)"
                    ),
                ));
            }
            if c > MAX_GRAINS {
                return Err(Error::input(
                    "grains.count",
                    format!(
                        "must be at most {MAX_GRAINS} (the engines index grains with 32 bits), got {c}"
                    ),
                ));
            }
            (c as usize, "grains.count")
        }
        (None, Some(n)) => {
            let allowed = format!(
                "in (0, {MAX_DENSITY}] d⁻² (close packing is 1.1547; the initial lattice reaches {MAX_DENSITY})"
            );
            finite("grains.density", n, &allowed)?;
            if !(n > 0.0 && n <= MAX_DENSITY) {
                return Err(Error::input(
                    "grains.density",
                    format!("must be {allowed}, got {}", Num(n)),
                ));
            }
            let c = (n * free).round();
            if c > MAX_GRAINS as f64 {
                return Err(box_too_large(bx, n, c, covered));
            }
            if c == 0.0 {
                return Err(Error::input(
                    "grains.density",
                    format!("gives no grain in the free area {free:.1} d²"),
                ));
            }
            (c as usize, bx.key)
        }
        (None, None) => {
            return Err(Error::input(
                "grains.density",
                "missing; give grains.density (d⁻²) or grains.count",
            ));
        }
    };
    Ok(Grains {
        count,
        density: count as f64 / free,
        key,
    })
}

/// The box gives `count` grains at density `n`, more than the engines'
/// 32-bit indices allow: the error names the box key and its largest value
/// (`covered`: the intruders' area, d²).
pub(super) fn box_too_large(bx: &BoxDims, n: f64, count: f64, covered: f64) -> Error {
    // (An area too large for f64 leaves the covered area NaN: none then.)
    let covered = if covered.is_finite() { covered } else { 0.0 };
    let max_area = MAX_GRAINS as f64 / n + covered;
    let (what, allowed) = if bx.key == "box.size" {
        (
            format!("{} d", bx.lx),
            format!("must be at most {:.0} d", max_area.sqrt().floor()),
        )
    } else {
        (
            format!("{} × {} d", bx.lx, bx.ly),
            format!("box.lx × box.ly must be at most {max_area:.4e} d²"),
        )
    };
    Error::input(
        bx.key,
        format!(
            "{what} at grains.density = {n} d⁻² gives {count:.4e} grains, more than the {MAX_GRAINS} \
             the engines' 32-bit grain indices allow: {allowed}"
        ),
    )
}

impl Grains {
    pub(super) fn section(&self) -> GrainsSection {
        GrainsSection {
            density: None,
            count: Some(self.count as u64),
        }
    }
}
