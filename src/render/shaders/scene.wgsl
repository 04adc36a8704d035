// The model, textured and simply lit, and coloured overlay lines (frame, view, curves).

struct Globals {
    view_proj: mat4x4<f32>,
    // xyz: direction the light travels (the camera's view direction).
    light_dir: vec4<f32>,
    // x: 1 for unlit.
    params: vec4<f32>,
};

struct Material {
    factor: vec4<f32>,
};

@group(0) @binding(0) var<uniform> globals: Globals;
@group(1) @binding(0) var base_color: texture_2d<f32>;
@group(1) @binding(1) var base_sampler: sampler;
@group(1) @binding(2) var<uniform> material: Material;

struct MeshIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
};

struct MeshOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) normal: vec3<f32>,
    @location(1) uv: vec2<f32>,
};

@vertex
fn vs_mesh(v: MeshIn) -> MeshOut {
    var out: MeshOut;
    out.clip = globals.view_proj * vec4<f32>(v.position, 1.0);
    out.normal = v.normal;
    out.uv = v.uv;
    return out;
}

@fragment
fn fs_mesh(f: MeshOut) -> @location(0) vec4<f32> {
    let c = textureSample(base_color, base_sampler, f.uv) * material.factor;
    if (globals.params.x > 0.5) {
        return vec4<f32>(c.rgb, 1.0);
    }
    // Two-sided headlight: surfaces seen from inside (the glass's bowl) are lit as well.
    let n = normalize(f.normal);
    let lambert = abs(dot(n, globals.light_dir.xyz));
    return vec4<f32>(c.rgb * (0.3 + 0.7 * lambert), 1.0);
}

struct LineIn {
    @location(0) position: vec3<f32>,
    @location(1) color: vec4<f32>,
};

struct LineOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) color: vec4<f32>,
};

@vertex
fn vs_line(v: LineIn) -> LineOut {
    var out: LineOut;
    out.clip = globals.view_proj * vec4<f32>(v.position, 1.0);
    // Drawn slightly toward the viewer so curves on the surface are not hidden by it.
    out.clip.z = out.clip.z - 0.0005 * out.clip.w;
    out.color = v.color;
    return out;
}

@fragment
fn fs_line(f: LineOut) -> @location(0) vec4<f32> {
    return f.color;
}
