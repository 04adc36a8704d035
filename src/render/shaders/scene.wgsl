// The model, shaded with glTF's metallic-roughness model (GGX specular with Smith-Schlick
// visibility and Schlick Fresnel, Lambert diffuse), normal-mapped in its tangent frame
// (B = (N x T) w), lit by one directional light and a sky/ground hemisphere, plus emission;
// and coloured overlay lines (frame, view, curves).

struct Globals {
    view_proj: mat4x4<f32>,
    // xyz: direction the light travels.
    light_dir: vec4<f32>,
    // x: 1 for unlit (base colour only).
    params: vec4<f32>,
    // The camera position (w = 1), or the direction toward it for an orthographic view (w = 0).
    eye: vec4<f32>,
};

struct Material {
    factor: vec4<f32>,
    // x: emissive scale, y: 1 where the normal texture holds relief.
    params: vec4<f32>,
};

@group(0) @binding(0) var<uniform> globals: Globals;
@group(1) @binding(0) var base_color: texture_2d<f32>;
@group(1) @binding(1) var base_sampler: sampler;
@group(1) @binding(2) var<uniform> material: Material;
@group(1) @binding(3) var normal_map: texture_2d<f32>;
@group(1) @binding(4) var orm_map: texture_2d<f32>;
@group(1) @binding(5) var emissive_map: texture_2d<f32>;

struct MeshIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) tangent: vec4<f32>,
};

struct MeshOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) normal: vec3<f32>,
    @location(1) uv: vec2<f32>,
    @location(2) tangent: vec4<f32>,
    @location(3) world: vec3<f32>,
};

@vertex
fn vs_mesh(v: MeshIn) -> MeshOut {
    var out: MeshOut;
    out.clip = globals.view_proj * vec4<f32>(v.position, 1.0);
    out.normal = v.normal;
    out.uv = v.uv;
    out.tangent = v.tangent;
    out.world = v.position;
    return out;
}

const PI: f32 = 3.14159265;

fn ggx_specular(n: vec3<f32>, v: vec3<f32>, l: vec3<f32>, roughness: f32, f0: vec3<f32>) -> vec3<f32> {
    let h = normalize(v + l);
    let nl = max(dot(n, l), 0.0);
    let nv = max(dot(n, v), 1e-4);
    let nh = max(dot(n, h), 0.0);
    let a = max(roughness * roughness, 0.002);
    let a2 = a * a;
    let d = a2 / (PI * pow(nh * nh * (a2 - 1.0) + 1.0, 2.0));
    let k = a / 2.0;
    let vis = 1.0 / ((nl * (1.0 - k) + k) * (nv * (1.0 - k) + k) * 4.0);
    let f = f0 + (vec3<f32>(1.0) - f0) * pow(1.0 - max(dot(v, h), 0.0), 5.0);
    return d * vis * f * nl;
}

@fragment
fn fs_mesh(f: MeshOut) -> @location(0) vec4<f32> {
    let c = textureSample(base_color, base_sampler, f.uv) * material.factor;
    if (globals.params.x > 0.5) {
        return vec4<f32>(c.rgb, 1.0);
    }
    var v = globals.eye.xyz;
    if (globals.eye.w > 0.5) {
        v = globals.eye.xyz - f.world;
    }
    v = normalize(v);
    // Two-sided: a surface seen from behind (the glass's bowl) is shaded as its front.
    var ng = normalize(f.normal);
    var side = 1.0;
    if (dot(ng, v) < 0.0) {
        ng = -ng;
        side = -1.0;
    }
    var n = ng;
    let t_len = length(f.tangent.xyz);
    if (material.params.y > 0.5 && t_len > 1e-6) {
        let t = f.tangent.xyz / t_len;
        let b = cross(ng, t) * f.tangent.w * side;
        let tn = textureSample(normal_map, base_sampler, f.uv).xyz * 2.0 - vec3<f32>(1.0);
        n = normalize(tn.x * t + tn.y * b + tn.z * ng);
    }
    let orm = textureSample(orm_map, base_sampler, f.uv);
    let occlusion = orm.r;
    let roughness = clamp(orm.g, 0.03, 1.0);
    let metallic = clamp(orm.b, 0.0, 1.0);
    let albedo = c.rgb;
    let f0 = mix(vec3<f32>(0.04), albedo, metallic);
    let diffuse = albedo * (1.0 - metallic);
    let l = -normalize(globals.light_dir.xyz);
    let nl = max(dot(n, l), 0.0);
    let light = 2.6 * (diffuse / PI * nl + ggx_specular(n, v, l, roughness, f0));
    // Hemisphere: sky above, ground below, both dim.
    let up = 0.5 + 0.5 * n.y;
    let ambient = mix(vec3<f32>(0.10, 0.09, 0.08), vec3<f32>(0.30, 0.32, 0.36), up);
    let env = ambient * (diffuse + f0 * (1.0 - roughness) * 0.5) * occlusion;
    let emission = textureSample(emissive_map, base_sampler, f.uv).rgb * material.params.x;
    return vec4<f32>(light + env + emission, 1.0);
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
