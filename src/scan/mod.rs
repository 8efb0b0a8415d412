//! Scans: many runs of one scene that differ in a few keys, as one unit of
//! work. A scan file (TOML, `version = 1`) names a base scene (`scene =
//! "file.toml"`, relative to the scan file, or `preset = "NAME"`), fixed
//! overrides in `[set]` and the keys to vary in `[vary]`, each a list; the
//! scan is their Cartesian product, the first key varying slowest and the
//! last fastest, in the order the file writes them. The built-in scans
//! ([`BUILTIN_NAMES`]) are unions of such products.
//!
//! `casimir scan` runs each point in its own folder, `DIR/points/NAME/`,
//! with the normal outputs of `casimir run`, its checkpoint and a `done`
//! marker, so that rerunning the scan skips finished points and resumes
//! the others, and a longer `run.duration` extends every point. Points are
//! dealt to shards round robin (point i to shard i mod N), so N processes
//! share a scan without talking to each other; `DIR/scan.json` lists the
//! points for [`merge`], which collects them into one table and figures.
//!
//! Bad scan files are bad input like bad scenes: exit status 2, one line
//! naming the key, nothing written. Every point's scene is resolved (and so
//! checked) before the first one runs.

mod builtin;
mod file;
mod folder;
pub mod merge;
mod run;
mod shard;
mod spec;

pub use builtin::{BUILTIN_NAMES, SIZES, builtin};
pub use file::{load_scan, parse_scan, value_text};
pub use folder::{
    MANIFEST_FILE, Manifest, ManifestPoint, PointState, point_dir, point_state, prepare,
    read_manifest,
};
pub use run::{ScanOptions, ScanReport, default_jobs, run};
pub use shard::Shard;
pub use spec::{Base, Point, Product, Scan, ScanSpec};

/// The scan file's schema version.
pub const SCAN_VERSION: u32 = 1;

/// Most points a scan may have.
pub const MAX_POINTS: usize = 100_000;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::Result;
    use std::path::Path;

    fn spec(text: &str) -> Result<ScanSpec> {
        parse_scan(text, Path::new("test.toml"))
    }

    /// The README's example: 3 separations × 2 seeds, the seed fastest, in
    /// the file's key order (which is not alphabetical here).
    #[test]
    fn cartesian_product_follows_the_file_order() {
        let s = spec(
            "version = 1\npreset = \"paper-l60\"\n[set]\n\"run.duration\" = 40.0\n[vary]\n\
             \"run.seed\" = [1, 2]\n\"intruders.separation\" = [12.0, 16.0, 20.0]\n",
        )
        .unwrap()
        .resolve(&[])
        .unwrap();
        assert_eq!(s.varied, ["run.seed", "intruders.separation"]);
        let seeds: Vec<u64> = s.points.iter().map(|p| p.scene.seed).collect();
        assert_eq!(seeds, [1, 1, 1, 2, 2, 2]);
        let r: Vec<f64> = s
            .points
            .iter()
            .map(|p| p.scene.intruders[1].x - p.scene.intruders[0].x)
            .collect();
        assert_eq!(r, [12.0, 16.0, 20.0, 12.0, 16.0, 20.0]);
        assert_eq!(s.points[4].name, "004-run.seed=2-intruders.separation=16");
        assert!(s.points.iter().all(|p| p.scene.duration == 40.0));
    }

    #[test]
    fn shards_split_the_points_round_robin() {
        let shards: Vec<Shard> = (0..3)
            .map(|i| Shard::parse(&format!("{i}/3"), "--shard").unwrap())
            .collect();
        for i in 0..10 {
            assert_eq!(shards.iter().filter(|s| s.owns(i)).count(), 1);
        }
        for bad in ["3/3", "1", "a/2", "0/0", "-1/2"] {
            assert!(Shard::parse(bad, "--shard").is_err(), "{bad}");
        }
        let env = |id: &'static str, count: &'static str, min: Option<&'static str>| {
            move |k: &str| match k {
                "SLURM_ARRAY_TASK_ID" => Some(id.to_string()),
                "SLURM_ARRAY_TASK_COUNT" => Some(count.to_string()),
                "SLURM_ARRAY_TASK_MIN" => min.map(str::to_string),
                _ => None,
            }
        };
        let s = Shard::from_slurm(env("5", "4", Some("3")))
            .unwrap()
            .unwrap();
        assert_eq!(s, Shard { index: 2, count: 4 });
        assert!(Shard::from_slurm(env("7", "4", Some("3"))).is_err());
        assert_eq!(Shard::from_slurm(|_| None).unwrap(), None);
    }

    #[test]
    fn builtin_scans_resolve() {
        let counts: Vec<usize> = BUILTIN_NAMES
            .iter()
            .map(|n| builtin(n).unwrap().resolve(&[]).unwrap().points.len())
            .collect();
        assert_eq!(counts, [87, 11, 12]);
        let p = builtin("paper-force").unwrap().resolve(&[]).unwrap();
        let last60 = &p.points[43].scene;
        assert_eq!(
            (last60.lx, last60.intruders[1].x - last60.intruders[0].x),
            (60.0, 30.0)
        );
        let last = &p.points[86].scene;
        assert_eq!(
            (last.lx, last.intruders[1].x - last.intruders[0].x),
            (80.0, 40.0)
        );
    }
}
