//! The small test scenes that several test files share, as TOML text (some
//! tests parse it, some write it out for the command line).

/// The driven gas of the tests (n = 0.366, α = 0.8, Γ = 1, τ = 0.1) in an
/// L × L box, followed by `rest` (further sections, e.g. `[run]`).
pub fn driven(l: f64, rest: &str) -> String {
    format!(
        "version = 1\n[box]\nsize = {l:?}\n[grains]\ndensity = 0.366\n[collisions]\n\
         restitution = 0.8\n[bath]\ngamma = 1.0\ntau = 0.1\n{rest}"
    )
}

/// [`driven`] at L = 20 with two intruders of D = 4 at R = 8 (137 grains),
/// followed by `run` (the `[run]` section).
pub fn driven_pair(run: &str) -> String {
    driven(
        20.0,
        &format!("[intruders]\ndiameter = 4.0\nseparation = 8.0\n{run}"),
    )
}
