//! Built-in scenes, kept as TOML text so `casimir scene --preset NAME` prints
//! exactly what a user can copy and edit.

/// Names of the built-in scenes, in the order `casimir scene --list` shows.
pub const PRESET_NAMES: [&str; 4] = ["paper-l60", "paper-l80", "driven-bulk", "elastic-disks"];

const PAPER_BODY: &str = r#"
[grains]
density = 0.366          # d^-2, over the area outside the intruders

[collisions]
restitution = 0.8

[bath]
gamma = 1.0              # energy per grain per unit time; sets t0 and e0
tau = 0.1                # t0, mean time between a grain's kicks

[intruders]
diameter = 8.0           # d
separation = 20.0        # d, centre to centre along x, symmetric about the box centre

[run]
duration = 10020.0       # t0, measured (300 force windows)
equilibration = 100.0    # t0, not measured
window = 33.4            # t0, force window (about 100 collisions per grain)
seed = 1
engine = "event"
"#;

/// The TOML text of a built-in scene, or `None` for an unknown name.
pub fn preset_text(name: &str) -> Option<String> {
    let text = match name {
        "paper-l60" => format!(
            "# Cattuto et al., PRL 96, 178001 (2006): two intruders in a driven granular fluid, L = 60 d.\nversion = 1\n\n[box]\nsize = 60.0             # d\n{PAPER_BODY}"
        ),
        "paper-l80" => format!(
            "# Cattuto et al., PRL 96, 178001 (2006): two intruders in a driven granular fluid, L = 80 d.\nversion = 1\n\n[box]\nsize = 80.0             # d\n{PAPER_BODY}"
        ),
        "driven-bulk" => format!(
            "# paper-l60 without intruders: the homogeneous driven state.\nversion = 1\n\n[box]\nsize = 60.0             # d\n{}",
            PAPER_BODY.replace(
                "[intruders]\ndiameter = 8.0           # d\nseparation = 20.0        # d, centre to centre along x, symmetric about the box centre\n\n",
                ""
            )
        ),
        "elastic-disks" => r#"# Equilibrium hard disks: alpha = 1, no bath, no intruders.
version = 1

[box]
size = 80.0              # d

[grains]
density = 0.366          # d^-2

[collisions]
restitution = 1.0

[initial]
temperature = 1.0        # sets the energy unit e0

[run]
duration = 200.0         # t0
equilibration = 10.0     # t0
seed = 1
engine = "event"
"#
        .to_string(),
        _ => return None,
    };
    Some(text)
}
