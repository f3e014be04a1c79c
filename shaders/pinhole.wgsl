// Pinhole novel view: perspective projection x = fx X/Z + cx, y = fy Y/Z + cy
// (camera::Pinhole), written in clip space with w = Z so the rasteriser interpolates
// perspective-correctly. Depth near/Z (reversed).

@vertex
fn vs_pinhole(v: VertexIn) -> VertexOut {
    let q = to_view(v.position);
    let k = params.intrinsics;
    let w = params.size.x;
    let h = params.size.y;
    // Framebuffer x = pixel x + 0.5 (pixel centres at integers); NDC = 2 fb / W - 1, times w = Z.
    let fb_x = k.x * q.x + (k.z + 0.5) * q.z;
    let fb_y = k.y * q.y + (k.w + 0.5) * q.z;
    var out: VertexOut;
    out.clip = vec4<f32>(2.0 * fb_x / w - q.z, q.z - 2.0 * fb_y / h, params.size.z, q.z);
    out.color = v.color;
    out.uv = v.uv;
    out.column = 0u;
    return out;
}
