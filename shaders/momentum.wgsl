// The momentum of a submission's last step, one invocation per replica
// (includes common, accum): accum.wgsl `fold_momentum`, after the finish
// kernel. Every earlier step is folded by the next step's resolve kernel.
// Dispatched only when the scene has a bath or intruders; otherwise P
// keeps its initial value, zero.

@compute @workgroup_size(GRAIN_WG)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let r = gid.x;
    if (r < params.replicas) {
        fold_momentum(r);
    }
}
