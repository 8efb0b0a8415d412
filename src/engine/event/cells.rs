//! The cell grid of the event engine: cells at least one grain diameter
//! wide, so a grain can only touch grains in its own and the eight
//! neighbouring cells until it crosses into another cell; member lists
//! threaded through the grain records (a cell holds at most a few grains, so a
//! move is O(1)); and, per cell, the intruders a grain whose
//! centre is in that cell can touch. Neighbours are reached through explicit
//! periodic image shifts (from the cell offsets) rather than the minimum
//! image convention, which picks the wrong image when a pair that will touch
//! is still more than half a box apart along an axis (small boxes, large
//! intruders).

use crate::physics::Vec2;
use crate::scene::Intruder;

/// "No grain" in the member lists.
pub const NONE: u32 = u32::MAX;

/// An image of an intruder: its index and the shift of its centre.
#[derive(Debug, Clone, Copy)]
pub struct IntruderImage {
    /// Intruder index.
    pub id: u16,
    /// Periodic shift (multiples of Lx, Ly) of the intruder's centre.
    pub shift: Vec2,
}

/// A record that carries its successor in its cell's member list. The
/// successor lives in the grain record itself, which a neighbour scan reads
/// anyway: one cache line per neighbour instead of two. Lists are singly
/// linked: a cell holds at most a few grains, so finding a predecessor to unlink
/// is a step or two through records the scan around the cell has just read,
/// and each grain's cell is kept by the engine, in the record its events
/// read.
pub trait Member {
    /// The next grain in the same cell (or [`NONE`]).
    fn next(&self) -> u32;
    /// Sets the next grain.
    fn set_next(&mut self, next: u32);
}

/// Cell grid over a periodic Lx × Ly box.
#[derive(Debug, Clone)]
pub struct Cells {
    /// Cells along x and y.
    pub nx: usize,
    /// Cells along y.
    pub ny: usize,
    /// Cell width and height (d).
    pub wx: f64,
    /// Cell height (d).
    pub wy: f64,
    head: Vec<u32>,
    /// CSR lists of intruder images reachable from each cell.
    wall_start: Vec<u32>,
    intruder_images: Vec<IntruderImage>,
    lx: f64,
    ly: f64,
}

impl Cells {
    /// A grid with cells of at least `min_width` (≥ d), all empty. With
    /// `even_columns` the columns are an even number (one fewer when the
    /// widest fit is odd), so that the midline x = L/2 is a cell boundary
    /// and every grain crossing it has an event there (`observe.plane_stress`).
    pub fn new(
        lx: f64,
        ly: f64,
        min_width: f64,
        intruders: &[Intruder],
        even_columns: bool,
    ) -> Self {
        let mut nx = ((lx / min_width).floor() as usize).max(1);
        if even_columns && nx % 2 == 1 && nx > 1 {
            nx -= 1;
        }
        let ny = ((ly / min_width).floor() as usize).max(1);
        let (wx, wy) = (lx / nx as f64, ly / ny as f64);
        // An intruder image is listed in a cell if a grain centre in the
        // cell's rectangle can be at contact distance (D + d)/2 from it.
        let mut wall_start = Vec::with_capacity(nx * ny + 1);
        let mut intruder_images = Vec::new();
        for c in 0..nx * ny {
            wall_start.push(intruder_images.len() as u32);
            let (xc, yc) = (((c % nx) as f64 + 0.5) * wx, ((c / nx) as f64 + 0.5) * wy);
            for (k, w) in intruders.iter().enumerate() {
                let reach = 0.5 * (w.diameter + 1.0) * (1.0 + 1e-12);
                for sy in [-1.0, 0.0, 1.0] {
                    for sx in [-1.0, 0.0, 1.0] {
                        let shift = Vec2::new(sx * lx, sy * ly);
                        let dx = rect_distance(w.x + shift.x - xc, 0.5 * wx);
                        let dy = rect_distance(w.y + shift.y - yc, 0.5 * wy);
                        if dx * dx + dy * dy <= reach * reach {
                            intruder_images.push(IntruderImage {
                                id: k as u16,
                                shift,
                            });
                        }
                    }
                }
            }
        }
        wall_start.push(intruder_images.len() as u32);
        Cells {
            nx,
            ny,
            wx,
            wy,
            head: super::pages::build(nx * ny, |_| NONE),
            wall_start,
            intruder_images,
            lx,
            ly,
        }
    }

    /// Bytes held.
    pub fn memory_bytes(&self) -> usize {
        4 * (self.head.capacity() + self.wall_start.capacity())
            + std::mem::size_of::<IntruderImage>() * self.intruder_images.capacity()
    }

    /// The cell containing point (x, y) in the box.
    pub fn cell_at(&self, x: f64, y: f64) -> usize {
        let cx = ((x / self.wx) as usize).min(self.nx - 1);
        let cy = ((y / self.wy) as usize).min(self.ny - 1);
        cy * self.nx + cx
    }

    /// Puts grain `i` (of the records `m`) into cell `c`.
    #[inline]
    pub fn insert(&mut self, m: &mut [impl Member], i: usize, c: usize) {
        m[i].set_next(self.head[c]);
        self.head[c] = i as u32;
    }

    /// Takes grain `i` (of the records `m`) out of its cell `c`.
    #[inline]
    pub fn remove(&mut self, m: &mut [impl Member], i: usize, c: usize) {
        let next = m[i].next();
        let mut k = self.head[c];
        if k as usize == i {
            self.head[c] = next;
            return;
        }
        loop {
            debug_assert!(k != NONE, "grain {i} is not in cell {c}");
            let after = m[k as usize].next();
            if after as usize == i {
                m[k as usize].set_next(next);
                return;
            }
            k = after;
        }
    }

    /// Empties every cell.
    pub fn clear(&mut self) {
        self.head.fill(NONE);
    }

    /// The 9 cells around `c`, itself first, each with the shift to add to
    /// the positions of its grains to see them from cell `c` (periodic wrap).
    /// Computed rather than stored: a table would cost more memory than the
    /// grains.
    #[inline]
    pub fn stencil(&self, c: usize) -> [(u32, Vec2); 9] {
        let (nx, ny) = (self.nx, self.ny);
        let (cx, cy) = (c % nx, c / nx);
        let xs = [
            (cx, 0.0),
            if cx == 0 {
                (nx - 1, -self.lx)
            } else {
                (cx - 1, 0.0)
            },
            if cx + 1 == nx {
                (0, self.lx)
            } else {
                (cx + 1, 0.0)
            },
        ];
        let ys = [
            (cy, 0.0),
            if cy == 0 {
                (ny - 1, -self.ly)
            } else {
                (cy - 1, 0.0)
            },
            if cy + 1 == ny {
                (0, self.ly)
            } else {
                (cy + 1, 0.0)
            },
        ];
        let mut s = [(0u32, Vec2::ZERO); 9];
        for (a, &(y, sy)) in ys.iter().enumerate() {
            for (b, &(x, sx)) in xs.iter().enumerate() {
                s[3 * a + b] = ((y * nx + x) as u32, Vec2::new(sx, sy));
            }
        }
        s
    }

    /// The cell at index offset `d` (|d| ≤ nx + 1) from cell `c`, wrapped
    /// into the grid: the cell next to `c` for d = ±1, ±nx. For prefetch
    /// hints only: it saves the division that finding the column takes, at
    /// the price of naming the far end of the neighbouring row for d = ±1 at
    /// the left and right edges. A hint may be wrong; no result depends on it.
    #[inline(always)]
    pub fn near(&self, c: usize, d: isize) -> usize {
        let n = self.head.len() as isize;
        let x = c as isize + d;
        (if x < 0 {
            x + n
        } else if x >= n {
            x - n
        } else {
            x
        }) as usize
    }

    /// The nine cells around `c` as [`Cells::near`] names them.
    #[inline(always)]
    pub fn stencil_hint(&self, c: usize) -> [usize; 9] {
        let nx = self.nx as isize;
        let mut out = [0; 9];
        for (k, d) in [-nx - 1, -nx, -nx + 1, -1, 0, 1, nx - 1, nx, nx + 1]
            .into_iter()
            .enumerate()
        {
            out[k] = self.near(c, d);
        }
        out
    }

    /// The list heads of the nine cells around `c` as
    /// [`Cells::stencil_hint`] names them; away from the first and last row
    /// without the wrap tests.
    #[inline(always)]
    pub fn stencil_heads(&self, c: usize) -> [u32; 9] {
        let nx = self.nx;
        if c > nx && c + nx + 1 < self.head.len() {
            let r = &self.head[c - nx - 1..c + nx + 2];
            let m = 2 * nx;
            [
                r[0],
                r[1],
                r[2],
                r[nx],
                r[nx + 1],
                r[nx + 2],
                r[m],
                r[m + 1],
                r[m + 2],
            ]
        } else {
            self.stencil_hint(c).map(|cell| self.head[cell])
        }
    }

    /// Asks for the list heads of the three cell rows around cell `c`.
    #[inline(always)]
    pub fn prefetch_rows(&self, c: usize) {
        let nx = self.nx as isize;
        for d in [-nx, 0, nx] {
            super::prefetch::prefetch(&self.head[self.near(c, d)]);
        }
    }

    /// The cell offsets (x, y) of a stencil place (see [`Cells::stencil`]).
    #[inline(always)]
    fn side_offset(side: u8) -> (isize, isize) {
        const D: [isize; 3] = [0, -1, 1];
        (D[side as usize % 3], D[side as usize / 3])
    }

    /// Asks for the list heads of the row of cells beyond the three rows
    /// around `c` on the side of stencil place `side`: the row the stencil
    /// of a grain in that place adds (none if it is in `c`'s row).
    #[inline(always)]
    pub fn prefetch_far_row(&self, c: usize, side: u8) {
        let nx = self.nx as isize;
        let (dx, dy) = Self::side_offset(side);
        if dy != 0 {
            super::prefetch::prefetch(&self.head[self.near(c, 2 * dy * nx + dx)]);
        }
    }

    /// The cells that the stencil of a grain in stencil place `side` of `c`
    /// has and `c`'s stencil lacks, as [`Cells::near`] names them: none for
    /// `c` itself, three for a side, five for a corner.
    #[inline(always)]
    pub fn far_cells(&self, c: usize, side: u8) -> ([usize; 5], usize) {
        let nx = self.nx as isize;
        let (dx, dy) = Self::side_offset(side);
        let mut out = [c; 5];
        let mut k = 0;
        if dy != 0 {
            for x in [-1, 0, 1] {
                out[k] = self.near(c, 2 * dy * nx + dx + x);
                k += 1;
            }
        }
        if dx != 0 {
            for y in [-1, 0, 1] {
                // The corner cell is in the row above when dy ≠ 0.
                if dy != 0 && y == dy {
                    continue;
                }
                out[k] = self.near(c, 2 * dx + (dy + y) * nx);
                k += 1;
            }
        }
        (out, k)
    }

    /// First grain of cell `c` (or [`NONE`]).
    #[inline]
    pub fn head(&self, c: usize) -> u32 {
        self.head[c]
    }

    /// Intruder images a grain in cell `c` can touch.
    #[inline]
    pub fn intruders(&self, c: usize) -> &[IntruderImage] {
        &self.intruder_images[self.wall_start[c] as usize..self.wall_start[c + 1] as usize]
    }
}

/// Distance from a point at offset `d` from a slab's centre to the slab of
/// half-width `h` (0 inside).
fn rect_distance(d: f64, h: f64) -> f64 {
    (d.abs() - h).max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeSet;

    struct Rec(u32);

    impl Member for Rec {
        fn next(&self) -> u32 {
            self.0
        }
        fn set_next(&mut self, next: u32) {
            self.0 = next;
        }
    }

    /// Away from the grid's edges, the cells `far_cells` names for a partner
    /// in each stencil place are exactly the partner's stencil less the
    /// grain's own, both taken from the exact `stencil`.
    #[test]
    fn far_cells_are_the_partners_stencil_less_the_own() {
        let cells = Cells::new(10.0, 8.0, 1.0, &[], false);
        let set = |c: usize| -> BTreeSet<usize> {
            cells.stencil(c).iter().map(|&(k, _)| k as usize).collect()
        };
        for cy in 2..cells.ny - 2 {
            for cx in 2..cells.nx - 2 {
                let c = cy * cells.nx + cx;
                for (side, &(j, _)) in cells.stencil(c).iter().enumerate() {
                    let want: BTreeSet<usize> =
                        set(j as usize).difference(&set(c)).copied().collect();
                    let (far, n) = cells.far_cells(c, side as u8);
                    let got: BTreeSet<usize> = far[..n].iter().copied().collect();
                    assert_eq!(got.len(), n, "cell {c}, place {side}: repeats");
                    assert_eq!(got, want, "cell {c}, place {side}");
                }
            }
        }
    }

    /// The nine heads read without wrap tests are those of the nine cells
    /// `stencil_hint` names, in every cell of the grid (edges included).
    #[test]
    fn stencil_heads_are_the_heads_of_the_stencil_hint() {
        let mut cells = Cells::new(7.0, 5.0, 1.0, &[], false);
        let n = cells.nx * cells.ny;
        let mut recs: Vec<Rec> = (0..n).map(|_| Rec(NONE)).collect();
        // Every other cell holds one grain, numbered unlike the cell.
        for c in (0..n).step_by(2) {
            cells.insert(&mut recs, n - 1 - c, c);
        }
        for c in 0..n {
            let want = cells.stencil_hint(c).map(|k| cells.head(k));
            assert_eq!(cells.stencil_heads(c), want, "cell {c}");
        }
    }
}
