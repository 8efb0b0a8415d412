// Test kernel (includes common, philox): Philox4x32-10 of each counter with
// the key in params, for comparison with the CPU implementation.

@group(0) @binding(4) var<storage, read_write> words: array<vec4<u32>>;

@compute @workgroup_size(GRAIN_WG)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i < params.grains) {
        words[i] = philox4x32_10(words[i], vec2<u32>(params.key0, params.key1));
    }
}
