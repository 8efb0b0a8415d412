//! The GPU engine's settings (`[gpu]`).

use super::*;

// ---------------------------------------------------------------- [gpu]

/// GPU settings, dt in t0 (checked fully by the GPU engine, which knows its
/// limits).
pub(super) struct Gpu {
    /// Absent: the engine's default for the scene ([`crate::engine::gpu::default_dt`]).
    pub(super) dt: Option<f64>,
    pub(super) bath_mode: BathMode,
    pub(super) steps_per_command_buffer: u32,
}

pub(super) fn resolve_gpu(g: &GpuSection) -> Result<Gpu> {
    let dt = match g.dt {
        None => None,
        Some(dt) => Some(positive("gpu.dt", Some(dt), "t0")?),
    };
    let bath_mode = match g.bath_mode.as_deref().unwrap_or("poisson") {
        "white" => BathMode::White,
        "poisson" => BathMode::Poisson,
        other => {
            return Err(Error::input(
                "gpu.bath_mode",
                format!("must be \"white\" or \"poisson\", got \"{other}\""),
            ));
        }
    };
    let steps_per_command_buffer = match g.steps_per_command_buffer {
        None => 256,
        Some(s) if s >= 1 => s,
        Some(s) => {
            return Err(Error::input(
                "gpu.steps_per_command_buffer",
                format!("must be >= 1, got {s}"),
            ));
        }
    };
    Ok(Gpu {
        dt,
        bath_mode,
        steps_per_command_buffer,
    })
}

impl Gpu {
    pub(super) fn section(&self) -> GpuSection {
        GpuSection {
            dt: self.dt,
            bath_mode: Some(
                match self.bath_mode {
                    BathMode::White => "white",
                    BathMode::Poisson => "poisson",
                }
                .into(),
            ),
            steps_per_command_buffer: Some(self.steps_per_command_buffer),
        }
    }
}
