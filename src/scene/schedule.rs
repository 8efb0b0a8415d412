//! The schedule of a run's measurement, fixed by the scene alone: force
//! windows of `run.window` (then the remainder of the duration, if it is not
//! a whole number of windows), each cut into equal intervals of at most
//! [`INTERVAL_T0`]; without windows, the whole duration cut the same way.
//! The run loop advances interval by interval, and every per-interval
//! quantity (the error series, the samplers, the memory and disk the run
//! needs) counts from this one place. Times in any unit, consistently:
//! `t0` says how long a t0 is in it.

/// Longest interval (t0): the run loop checks for a stop request, reports
/// progress and may sample the configuration at every interval end.
pub const INTERVAL_T0: f64 = 1.0;

/// Relative slack in counting whole windows: a duration that is a whole
/// number of windows up to rounding counts them all.
const WHOLE: f64 = 1.0 + 1e-12;

/// Whole force windows in `duration` (0 without windows).
pub fn window_count(duration: f64, window: Option<f64>) -> u64 {
    window.map_or(0, |w| (duration / w * WHOLE).floor() as u64)
}

/// Intervals a segment of length `span` is cut into (at least one).
pub fn intervals_in(span: f64, t0: f64) -> u64 {
    (span / (INTERVAL_T0 * t0)).ceil().max(1.0) as u64
}

/// The length of the run's intervals: a window's share, or without windows
/// the duration's (the remainder of a windowed run may be cut finer).
pub fn interval_length(duration: f64, window: Option<f64>, t0: f64) -> f64 {
    let segment = window.unwrap_or(duration);
    segment / intervals_in(segment, t0) as f64
}

/// Measured intervals of a run: at most one sample of each per-interval
/// quantity each.
pub fn interval_count(duration: f64, window: Option<f64>, t0: f64) -> u64 {
    match window {
        None => intervals_in(duration, t0),
        Some(w) => {
            let windows = window_count(duration, Some(w));
            let rest = duration - windows as f64 * w;
            windows * intervals_in(w, t0)
                + if rest > 1e-9 * t0 {
                    intervals_in(rest, t0)
                } else {
                    0
                }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// paper-l60's windows of 33.4 t0 are 34 intervals of 0.98235… t0; 300
    /// windows of a 10 020 t0 run count all 300 despite rounding; 21 t0 in
    /// windows of 2 is 10 windows of 2 intervals and a remainder of 1.
    #[test]
    fn windows_and_intervals_of_known_schedules() {
        assert_eq!(window_count(10_020.0, Some(33.4)), 300);
        assert_eq!(window_count(0.3 * 3.0, Some(0.3)), 3);
        assert_eq!(window_count(5.0, None), 0);
        assert!((interval_length(10_020.0, Some(33.4), 1.0) - 33.4 / 34.0).abs() < 1e-15);
        assert_eq!(interval_count(10_020.0, Some(33.4), 1.0), 300 * 34);
        assert_eq!(interval_count(21.0, Some(2.0), 1.0), 21);
        assert_eq!(interval_count(2.5, None, 1.0), 3);
        assert_eq!(interval_length(2.5, None, 1.0), 2.5 / 3.0);
        // In internal units where a t0 is 0.5 of them.
        assert_eq!(interval_count(5.0, Some(1.0), 0.5), 10);
    }
}
