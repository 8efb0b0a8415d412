//! Counter-based random numbers: Philox4x32-10 (Salmon, Moraes, Dror and
//! Shaw, "Parallel random numbers: as easy as 1, 2, 3", SC'11; the
//! Random123 library). A draw is a pure function of (key, counter), so a
//! grain's kicks depend only on the seed, the grain and its kick number:
//! results do not depend on event order or thread scheduling, and the
//! state to save is a counter. `shaders/philox.wgsl` is the GPU twin.

const M0: u32 = 0xD251_1F53;
const M1: u32 = 0xCD9E_8D57;
const W0: u32 = 0x9E37_79B9;
const W1: u32 = 0xBB67_AE85;

#[inline(always)]
fn mulhilo(a: u32, b: u32) -> (u32, u32) {
    let p = (a as u64) * (b as u64);
    ((p >> 32) as u32, p as u32)
}

/// Philox4x32 with 10 rounds: four 32-bit words from a 128-bit counter and a
/// 64-bit key.
#[inline]
pub fn philox4x32_10(counter: [u32; 4], key: [u32; 2]) -> [u32; 4] {
    let mut c = counter;
    let mut k = key;
    for round in 0..10 {
        if round > 0 {
            k[0] = k[0].wrapping_add(W0);
            k[1] = k[1].wrapping_add(W1);
        }
        let (hi0, lo0) = mulhilo(M0, c[0]);
        let (hi1, lo1) = mulhilo(M1, c[2]);
        c = [hi1 ^ c[1] ^ k[0], lo1, hi0 ^ c[3] ^ k[1], lo0];
    }
    c
}

/// Uniform in (0, 1] from 32 bits (never 0, so logarithms are finite).
#[inline]
pub fn unit_open0(u: u32) -> f64 {
    (u as f64 + 1.0) * (1.0 / 4_294_967_296.0)
}

/// Uniform in (0, 1] with 53 bits from two words.
#[inline]
pub fn unit53(hi: u32, lo: u32) -> f64 {
    let bits = ((hi as u64) << 21) ^ (lo as u64 >> 11);
    ((bits & ((1u64 << 53) - 1)) as f64 + 1.0) * (1.0 / 9_007_199_254_740_992.0)
}

/// Streams of a run: the key is the seed, the counter (stream, index, a, b).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Streams {
    key: [u32; 2],
}

/// Stream ids keep independent uses of the generator apart.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum Stream {
    /// Bath kicks of one grain (event engine): index = grain, a/b = kick number.
    Kick = 1,
    /// GPU bath kicks: index = grain, a/b = step number.
    StepKick = 2,
}

impl Streams {
    /// Streams keyed by a run's seed (and replica).
    pub fn new(seed: u64) -> Self {
        Streams {
            key: [seed as u32, (seed >> 32) as u32],
        }
    }

    /// The key words (for the GPU twin).
    pub fn key(&self) -> [u32; 2] {
        self.key
    }

    /// Four words for (stream, index, n).
    #[inline]
    pub fn draw(&self, stream: Stream, index: u32, n: u64) -> [u32; 4] {
        philox4x32_10([stream as u32, index, n as u32, (n >> 32) as u32], self.key)
    }
}

/// Two independent standard normals from two uniforms in (0, 1] (Box–Muller).
#[inline]
pub fn box_muller(u1: f64, u2: f64) -> (f64, f64) {
    let r = (-2.0 * u1.ln()).sqrt();
    let (s, c) = (std::f64::consts::TAU * u2).sin_cos();
    (r * c, r * s)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Known-answer vectors of Philox4x32-10 from Random123's kat_vectors.
    #[test]
    fn philox_matches_random123_known_answers() {
        assert_eq!(
            philox4x32_10([0, 0, 0, 0], [0, 0]),
            [0x6627e8d5, 0xe169c58d, 0xbc57ac4c, 0x9b00dbd8]
        );
        assert_eq!(
            philox4x32_10([u32::MAX; 4], [u32::MAX; 2]),
            [0x408f276d, 0x41c83b0e, 0xa20bc7c6, 0x6d5451fd]
        );
        assert_eq!(
            philox4x32_10(
                [0x243f6a88, 0x85a308d3, 0x13198a2e, 0x03707344],
                [0xa4093822, 0x299f31d0]
            ),
            [0xd16cfe09, 0x94fdcceb, 0x5001e420, 0x24126ea1]
        );
    }

    #[test]
    fn uniforms_are_in_open_closed_unit_interval() {
        assert!(unit_open0(0) > 0.0 && unit_open0(u32::MAX) == 1.0);
        assert!(unit53(0, 0) > 0.0 && unit53(u32::MAX, u32::MAX) <= 1.0);
    }
}
