// Shared prelude of every cylstereo render pipeline; the Rust side prepends it to each
// pipeline's own file (WGSL has no includes). Frames and formulas mirror src/camera.
//
// Camera frame: X right, Y down, Z forward. Depth is reversed: the depth buffer holds
// near / distance (1 at the near plane, 0 at infinity) and the test keeps the greater value.

const PI: f32 = 3.14159265358979;
const TAU: f32 = 6.28318530717959;

// Per-pass constants; layout matches `render::pipeline::Params`.
struct Params {
    // World (mesh) frame -> view frame (the camera, or the eye circle's centre).
    view: mat4x4<f32>,
    // Pinhole intrinsics fx, fy, cx, cy in pixels (pixel centres at integers).
    intrinsics: vec4<f32>,
    // Output width, height (pixels), near distance (scene units), h_max of a cylindrical output.
    size: vec4<f32>,
    // Eye sign (-1 left, +1 right), ipd/2 (scene units), pole merge from / to (radians).
    ods: vec4<f32>,
    // x: 1 for a cylindrical output (rows linear in h = tan(phi)), 0 for equirectangular.
    flags: vec4<u32>,
}

// One mesh vertex: position (camera frame), linear RGB colour, texture coordinate.
struct Vertex {
    px: f32, py: f32, pz: f32,
    r: f32, g: f32, b: f32,
    u: f32, v: f32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> vertices: array<Vertex>;
// Triangles drawn by vertex pulling (three indices each); see ods.wgsl.
@group(0) @binding(2) var<storage, read> pulled: array<u32>;
@group(0) @binding(3) var base_color: texture_2d<f32>;
@group(0) @binding(4) var base_sampler: sampler;

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) color: vec3<f32>,
    @location(2) uv: vec2<f32>,
}

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) color: vec3<f32>,
    @location(1) uv: vec2<f32>,
    // Output column a columns-path fragment may land in (unused elsewhere).
    @location(2) @interpolate(flat) column: u32,
}

fn to_view(p: vec3<f32>) -> vec3<f32> {
    return (params.view * vec4<f32>(p, 1.0)).xyz;
}

// Vertical clip coordinate of elevation phi: equirectangular rows are linear in phi
// (row 0 = up = -pi/2), cylindrical rows linear in h = tan(phi) over [-h_max, h_max].
fn row_ndc(phi: f32) -> f32 {
    if params.flags.x == 1u {
        return -tan(phi) / params.size.w;
    }
    return -2.0 * phi / PI;
}

// Viewing-circle radius at elevation phi (linear pole merge), as OdsCamera::radius.
fn merge_radius(phi: f32) -> f32 {
    let lo = params.ods.z;
    let hi = params.ods.w;
    return params.ods.y * clamp((hi - abs(phi)) / (hi - lo), 0.0, 1.0);
}

// Unlit colour: vertex colour (linear) times the sRGB base-colour texture (decoded by the
// sampler). Alpha 1 marks covered pixels; the target is cleared to alpha 0.
fn shade(in: VertexOut) -> vec4<f32> {
    let tex = textureSample(base_color, base_sampler, in.uv).rgb;
    return vec4<f32>(in.color * tex, 1.0);
}

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    return shade(in);
}
