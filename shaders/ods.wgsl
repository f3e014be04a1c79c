// Panorama and ODS "fast" path: every vertex goes to the exact equirectangular (or
// cylindrical) position of the ray through it. Mirrors camera::OdsCamera::project (src/camera/ods.rs):
// with rho = |q.xz| and radius r,
//   theta = atan2(q.x, q.z) - sign * asin(r / rho),  tan(phi) = q.y / sqrt(rho^2 - r^2),
// where r = r(phi) is found by fixed-point steps r <- r(phi(r)). With ipd = 0 this is the mono
// panorama seen from the view centre.

// Fixed-point steps: each contracts the radius error by ~0.01 for points 0.5 m away with a
// 64 mm IPD (see OdsCamera::project), so 6 steps are far below f32 precision.
const RADIUS_STEPS: i32 = 6;
// Points closer to the axis than the viewing circle have no tangent ray; they are pushed just
// outside it (relative margin) so the projection stays finite.
const INSIDE_CIRCLE: f32 = 0.999;

// (theta, phi, distance from the eye along the ray) of view-frame point q.
fn ods_project(q: vec3<f32>) -> vec3<f32> {
    let rho = length(q.xz);
    var r = merge_radius(atan2(q.y, rho));
    for (var i = 0; i < RADIUS_STEPS; i++) {
        let rr = min(r, rho * INSIDE_CIRCLE);
        r = merge_radius(atan2(q.y, sqrt(rho * rho - rr * rr)));
    }
    let rr = min(r, rho * INSIDE_CIRCLE);
    let a = sqrt(max(rho * rho - rr * rr, 0.0));
    var shift = 0.0;
    if rho > 0.0 {
        shift = asin(rr / rho);
    }
    let theta = atan2(q.x, q.z) - params.ods.x * shift;
    return vec3<f32>(theta, atan2(q.y, a), length(vec2<f32>(a, q.y)));
}

fn ods_clip(p: vec3<f32>, theta: f32) -> vec4<f32> {
    // Column x <-> theta = 2 pi (x + 0.5) / W - pi, so NDC x = theta / pi.
    return vec4<f32>(theta / PI, row_ndc(p.y), params.size.z / max(p.z, 1e-30), 1.0);
}

// Triangles that cannot cross the seam: one projection per vertex, the mesh's own vertex buffer.
@vertex
fn vs_ods(v: VertexIn) -> VertexOut {
    let p = ods_project(to_view(v.position));
    var out: VertexOut;
    out.clip = ods_clip(p, p.x);
    out.color = v.color;
    out.uv = v.uv;
    out.column = 0u;
    return out;
}

// Triangles near the +-180 degree seam, pulled three indices at a time from `pulled`. The
// triangle's longitudes are unwrapped around its first corner, and instance i draws it shifted
// by (i - 1) * 2 pi: whichever copy straddles an image edge is clipped by the viewport, so the
// triangle appears split across the seam instead of smeared over the whole width. A triangle
// around the vertical axis (its longitudes wind once round) has no unwrapped position and is
// dropped (all corners at one point); the backdrop fills the pole it covered.
@vertex
fn vs_ods_seam(@builtin(vertex_index) vi: u32, @builtin(instance_index) ii: u32) -> VertexOut {
    let tri = vi / 3u;
    let corner = vi % 3u;
    var theta: array<f32, 3>;
    var proj: array<vec3<f32>, 3>;
    for (var k = 0u; k < 3u; k++) {
        let vert = vertices[pulled[3u * tri + k]];
        proj[k] = ods_project(to_view(vec3<f32>(vert.px, vert.py, vert.pz)));
    }
    var winding = 0.0;
    for (var k = 0u; k < 3u; k++) {
        let d = proj[(k + 1u) % 3u].x - proj[k].x;
        winding += d - TAU * round(d / TAU);
    }
    let d = proj[corner].x - proj[0].x;
    let unwrapped = proj[0].x + d - TAU * round(d / TAU);
    let shift = (f32(ii) - 1.0) * TAU;
    let vert = vertices[pulled[3u * tri + corner]];
    var out: VertexOut;
    out.clip = ods_clip(proj[corner], unwrapped + shift);
    // Winding of +-2 pi (vs 0) means the triangle encloses the axis.
    if abs(winding) > PI {
        out.clip = vec4<f32>(0.0, 0.0, 0.0, 1.0);
    }
    out.color = vec3<f32>(vert.r, vert.g, vert.b);
    out.uv = vec2<f32>(vert.u, vert.v);
    out.column = 0u;
    return out;
}
