// Declarations every kernel shares: the uniform structs and the buffers
// every kernel sees the same way, the workgroup sizes, the cell layout and
// the periodic-box helpers. Keep in sync with src/engine/gpu/layout.rs.
// A kernel's bind group holds only the globals its entry point uses.

const GRAIN_WG: u32 = 64u;
const MAX_INTRUDERS: u32 = 8u;
// Set in a grain's info word when a contact of round 1 changed its line.
const MOVED: u32 = 0x80000000u;

struct Params {
    grains: u32,
    replicas: u32,
    nx: u32,
    ny: u32,
    cells: u32,
    total_cells: u32,
    // Slots per cell: a cell's grains are slots[c·cap ..][..counts[c]].
    cap: u32,
    key0: u32,
    key1: u32,
    lx: f32,
    ly: f32,
    cell_x: f32,
    cell_y: f32,
    alpha: f32,
    collapse: f32,
    dt: f32,
    skin: f32,
    pad0: u32,
    pad1: u32,
    pad2: u32,
}

struct StepUniform {
    h: f32,
    kick_sigma: f32,
    kick_prob: f32,
    kick_mean: f32,
}

struct Clock {
    step_lo: u32,
    step_hi: u32,
    too_fast: atomic<u32>,
    overflow: atomic<u32>,
}

struct IntruderDiscs {
    w: array<vec4<f32>, MAX_INTRUDERS>,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<uniform> stepu: StepUniform;
@group(0) @binding(2) var<storage, read_write> clock: Clock;
@group(0) @binding(3) var<uniform> intruder_discs: IntruderDiscs;

// Minimum-image separation in the periodic box. round() ties to even, so
// min_image(-d) == -min_image(d) bit for bit.
fn min_image(d: vec2<f32>) -> vec2<f32> {
    let l = vec2<f32>(params.lx, params.ly);
    return d - l * round(d / l);
}

// Cell coordinates of a position in [0, L); the clamp keeps a position that
// rounding put at L in the last cell.
fn cell_coords(x: vec2<f32>) -> vec2<u32> {
    let cx = min(u32(max(x.x * params.cell_x, 0.0)), params.nx - 1u);
    let cy = min(u32(max(x.y * params.cell_y, 0.0)), params.ny - 1u);
    return vec2<u32>(cx, cy);
}

// Global index r·C + cy·nx + cx of the cell holding x in replica r.
fn cell_of(r: u32, x: vec2<f32>) -> u32 {
    let c = cell_coords(x);
    return r * params.cells + c.y * params.nx + c.x;
}

// Index of an invocation within its replica: the workgroups of a replica
// are folded into (x, y) when more than 65535 are needed, replicas run
// along z.
fn item_index(wid: vec3<u32>, nwg: vec3<u32>, lid: u32) -> u32 {
    return (wid.y * nwg.x + wid.x) * GRAIN_WG + lid;
}
