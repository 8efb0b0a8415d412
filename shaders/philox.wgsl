// Philox4x32-10 (Salmon, Moraes, Dror and Shaw, SC'11; Random123), the GPU
// twin of src/physics/rng.rs: the same words for the same (counter, key).
// WGSL has no 64-bit integers, so the 32×32→64 product is built from 16-bit
// halves.

fn mulhilo(a: u32, b: u32) -> vec2<u32> {
    let a0 = a & 0xFFFFu;
    let a1 = a >> 16u;
    let b0 = b & 0xFFFFu;
    let b1 = b >> 16u;
    let p00 = a0 * b0;
    let p01 = a0 * b1;
    let p10 = a1 * b0;
    let p11 = a1 * b1;
    let mid = (p00 >> 16u) + (p01 & 0xFFFFu) + (p10 & 0xFFFFu);
    let hi = p11 + (p01 >> 16u) + (p10 >> 16u) + (mid >> 16u);
    return vec2<u32>(hi, a * b);
}

fn philox4x32_10(counter: vec4<u32>, key: vec2<u32>) -> vec4<u32> {
    var c = counter;
    var k = key;
    for (var round = 0u; round < 10u; round++) {
        if (round > 0u) {
            k = k + vec2<u32>(0x9E3779B9u, 0xBB67AE85u);
        }
        let p0 = mulhilo(0xD2511F53u, c.x);
        let p1 = mulhilo(0xCD9E8D57u, c.z);
        c = vec4<u32>(p1.x ^ c.y ^ k.x, p1.y, p0.x ^ c.w ^ k.y, p0.y);
    }
    return c;
}

// Uniform in (0, 1] from the top 24 bits (exact in f32, never 0).
fn unit24(w: u32) -> f32 {
    return (f32(w >> 8u) + 1.0) * (1.0 / 16777216.0);
}

// Two standard normals from two uniforms in (0, 1] (Box–Muller).
fn box_muller(u1: f32, u2: f32) -> vec2<f32> {
    let r = sqrt(-2.0 * log(u1));
    let a = 6.2831855 * u2;
    return r * vec2<f32>(cos(a), sin(a));
}
