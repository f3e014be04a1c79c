// ODS by columns (the paper's construction): output column x is seen by a slit camera on the
// viewing circle, at o = sign * r(phi) * right(theta_x), looking along theta_x. Instance index =
// output column (draws pass first_instance = the first column of their sector), so no per-draw
// bindings change. A view-frame point q splits into a = q . forward, c = q . right and q.y; the
// slit camera sees it at elevation phi = atan2(q.y, a) and horizontal angle atan2(c - sign r, a)
// from the slit, which is mapped to pixels around the column's centre; fragments outside the
// column are discarded (fs_column).

@vertex
fn vs_column(v: VertexIn, @builtin(instance_index) column: u32) -> VertexOut {
    let q = to_view(v.position);
    let w = params.size.x;
    let theta = TAU * (f32(column) + 0.5) / w - PI;
    let s = sin(theta);
    let c = cos(theta);
    let a = q.x * s + q.z * c;
    let lateral = q.x * c - q.z * s;
    let phi = atan2(q.y, a);
    let off = lateral - params.ods.x * merge_radius(phi);
    // Framebuffer x of the column centre is column + 0.5; the slit angle maps at W / 2 pi px/rad.
    let fb_x = f32(column) + 0.5 + atan2(off, a) * w / TAU;
    var out: VertexOut;
    let dist = length(vec3<f32>(off, q.y, a));
    out.clip = vec4<f32>(2.0 * fb_x / w - 1.0, row_ndc(phi), params.size.z / max(dist, 1e-30), 1.0);
    out.color = v.color;
    out.uv = v.uv;
    out.column = column;
    return out;
}

@fragment
fn fs_column(in: VertexOut) -> @location(0) vec4<f32> {
    if u32(in.clip.x) != in.column {
        discard;
    }
    return shade(in);
}
