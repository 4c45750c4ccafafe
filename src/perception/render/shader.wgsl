// simgrasp's scene shader (render/lighting.rs has the model): a key light with a shadow map
// read through a comparison sampler (2 x 2 percentage-closer filtering), a fill light, ambient and a Blinn-Phong highlight into
// an RGBA8 target, and the bits of each fragment's camera-frame Z (an f32, metres) into an R32Uint
// target, so depth is read back metric, linear and exact on every backend (GL can neither copy
// depth textures nor render to R32Float). `vs_shadow` draws the shadow map from the key light.

struct Frame {
    clip_from_camera: mat4x4<f32>,
    camera_from_world: mat4x4<f32>,
    shadow_clip_from_world: mat4x4<f32>,
    // xyz: direction the key light travels, world frame, unit; w: its strength.
    key: vec4<f32>,
    // The same for the fill light.
    fill: vec4<f32>,
    // xyz: the camera's position, world frame; w: the ambient term.
    eye: vec4<f32>,
    // x: highlight strength; y: its exponent; z: one shadow-map texel in map coordinates;
    // w: 1 with shadows, -1 without.
    material: vec4<f32>,
};

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var shadow_map: texture_depth_2d;
@group(0) @binding(2) var shadow_sampler: sampler_comparison;

struct VertexIn {
    @location(0) position_world: vec3<f32>,
    @location(1) normal_world: vec3<f32>,
    @location(2) colour: vec3<f32>,
    @location(3) position_local: vec3<f32>,
    // texture.rs's `shader_params`: pattern code, 1 / scale (per metre), contrast, seed offset
    // (the code picks the pipeline; the shader does not read it).
    @location(4) texture: vec4<f32>,
};

// What a triangle carries the same at every vertex (its face normal, colour, texture) is flat:
// a CPU rasteriser interpolates every other value per pixel.
struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    // The face's unit normal, world frame, turned towards the eye.
    @location(0) @interpolate(flat) facing_normal: vec3<f32>,
    @location(1) @interpolate(flat) colour: vec3<f32>,
    @location(2) z_camera: f32,
    @location(3) position_world: vec3<f32>,
    @location(4) position_local: vec3<f32>,
    @location(5) @interpolate(flat) texture: vec4<f32>,
    // The point in the key light's shadow clip space (an affine map of the world point: the light's
    // view is orthographic, so interpolating it is exact), and the move of 1 mm along the face
    // normal there.
    @location(6) shadow_clip: vec3<f32>,
    @location(7) @interpolate(flat) shadow_offset: vec3<f32>,
    // The face's diffuse terms, key and fill (flat shading: one per face).
    @location(8) @interpolate(flat) diffuse: vec2<f32>,
};

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    let p_camera = frame.camera_from_world * vec4<f32>(v.position_world, 1.0);
    var out: VertexOut;
    out.clip = frame.clip_from_camera * p_camera;
    // Two-sided: a face seen from behind is lit as if it faced the camera. The eye is on one side
    // of the face's plane, so one vertex decides for the face.
    let face = v.normal_world;
    let n = select(-face, face, dot(face, frame.eye.xyz - v.position_world) >= 0.0);
    out.facing_normal = n;
    out.diffuse = vec2<f32>(max(dot(n, -frame.key.xyz), 0.0), max(dot(n, -frame.fill.xyz), 0.0));
    out.colour = v.colour;
    out.z_camera = p_camera.z;
    out.position_world = v.position_world;
    out.position_local = v.position_local;
    out.texture = v.texture;
    out.shadow_clip = (frame.shadow_clip_from_world * vec4<f32>(v.position_world, 1.0)).xyz;
    out.shadow_offset = (frame.shadow_clip_from_world * vec4<f32>(n * 0.001, 0.0)).xyz;
    return out;
}

@vertex
fn vs_shadow(v: VertexIn) -> @builtin(position) vec4<f32> {
    return frame.shadow_clip_from_world * vec4<f32>(v.position_world, 1.0);
}

// The fraction of the key light that reaches the point at shadow clip coordinates `c` (1 outside
// the map or without shadows).
fn key_visibility(c: vec3<f32>) -> f32 {
    if frame.material.w < 0.0 {
        return 1.0;
    }
    let uv = vec2<f32>(c.x * 0.5 + 0.5, 0.5 - c.y * 0.5);
    // One comparison through the bilinear comparison sampler: the 2 x 2 texels about the point,
    // each compared with the fragment's distance, weighted by its overlap (percentage-closer
    // filtering in hardware; more taps cost more than the rest of the shading on a CPU rasteriser).
    let lit = textureSampleCompare(shadow_map, shadow_sampler, uv, c.z);
    let inside = all(uv >= vec2<f32>(0.0)) && all(uv <= vec2<f32>(1.0)) && c.z <= 1.0;
    return select(1.0, lit, inside);
}

// Procedural textures (texture.rs has the patterns). An integer hash of a lattice point to [0, 1].
fn lattice(c: vec3<i32>) -> f32 {
    let h = ((bitcast<u32>(c.x) * 73856093u) ^ (bitcast<u32>(c.y) * 19349663u) ^ (bitcast<u32>(c.z) * 83492791u)) * 1274126177u;
    return f32(h >> 8u) / 16777215.0;
}

// Smooth value noise in [0, 1]: the lattice values blended by a cubic.
fn value_noise(p: vec3<f32>) -> f32 {
    let i = floor(p);
    let f = p - i;
    let u = f * f * (3.0 - 2.0 * f);
    let c = vec3<i32>(i);
    let x00 = mix(lattice(c), lattice(c + vec3<i32>(1, 0, 0)), u.x);
    let x10 = mix(lattice(c + vec3<i32>(0, 1, 0)), lattice(c + vec3<i32>(1, 1, 0)), u.x);
    let x01 = mix(lattice(c + vec3<i32>(0, 0, 1)), lattice(c + vec3<i32>(1, 0, 1)), u.x);
    let x11 = mix(lattice(c + vec3<i32>(0, 1, 1)), lattice(c + vec3<i32>(1, 1, 1)), u.x);
    return mix(mix(x00, x10, u.y), mix(x01, x11, u.y), u.z);
}

// Three octaves of value noise, in [0, 1] (each octave costs a CPU rasteriser as much as the rest
// of the shading).
fn fbm(p: vec3<f32>) -> f32 {
    let q = p * 2.03 + vec3<f32>(17.0, 31.0, 7.0);
    let r = q * 2.03 + vec3<f32>(17.0, 31.0, 7.0);
    return (0.5 * value_noise(p) + 0.25 * value_noise(q) + 0.125 * value_noise(r)) / 0.875;
}

// The patterns, each a value in [0, 1] at a point `p` of the pattern's own frame, scaled and
// offset (texture.rs's `Pattern`). Each has its own fragment entry point and pipeline below.
fn noise_pattern(p: vec3<f32>) -> f32 {
    return fbm(p);
}

fn paper_pattern(p: vec3<f32>) -> f32 {
    return fbm(vec3<f32>(p.x * 4.0, p.y * 24.0, p.z * 4.0));
}

fn wood_pattern(p: vec3<f32>) -> f32 {
    let r = length(p.xy) + 0.6 * value_noise(p * 0.5);
    let a = abs(fract(r) - 0.5) * 2.0;
    let a2 = a * a;
    return 1.0 - a2 * a2;
}

fn cloth_pattern(p: vec3<f32>) -> f32 {
    let warp = vec3<f32>(value_noise(p * 8.0) * 0.15);
    let q = (p + warp) * 10.0;
    let along = step(0.5, fract(q.x));
    let across = step(0.5, fract(q.y + 0.25));
    // Thread over thread: light where a warp thread is on top, dark where a weft one is, and
    // fibres' noise along each.
    let over = along * across + (1.0 - along) * (1.0 - across);
    return 0.2 + 0.5 * over + 0.3 * fbm(q * 3.0);
}

// The point of a fragment in its pattern's frame: texture.rs's `shader_params` are pattern code,
// 1 / scale (per metre), contrast and seed offset.
fn pattern_point(f: VertexOut) -> vec3<f32> {
    return f.position_local * f.texture.y + vec3<f32>(f.texture.w);
}

// The colour factor of a pattern value `t`: 1 + contrast (2 t - 1).
fn pattern_factor(f: VertexOut, t: f32) -> f32 {
    return 1.0 + f.texture.z * (t - 0.5) * 2.0;
}

struct FragmentOut {
    @location(0) colour: vec4<f32>,
    @location(1) z_camera_bits: u32,
};

// The plain surfaces' shader, and one per pattern (a pipeline each: a CPU rasteriser runs every
// branch of a fragment shader, so one shader choosing its pattern by a branch made every surface
// pay for all four patterns, and plain ones for them too).
@fragment
fn fs_main(f: VertexOut) -> FragmentOut {
    return shade(f, f.colour);
}

@fragment
fn fs_noise(f: VertexOut) -> FragmentOut {
    return shade(f, f.colour * pattern_factor(f, noise_pattern(pattern_point(f))));
}

@fragment
fn fs_paper(f: VertexOut) -> FragmentOut {
    return shade(f, f.colour * pattern_factor(f, paper_pattern(pattern_point(f))));
}

@fragment
fn fs_wood(f: VertexOut) -> FragmentOut {
    return shade(f, f.colour * pattern_factor(f, wood_pattern(pattern_point(f))));
}

@fragment
fn fs_cloth(f: VertexOut) -> FragmentOut {
    return shade(f, f.colour * pattern_factor(f, cloth_pattern(pattern_point(f))));
}

// Lights a fragment of diffuse colour `albedo`.
fn shade(f: VertexOut, albedo: vec3<f32>) -> FragmentOut {
    // Flat shading: the face's unit normal, turned towards the eye by the vertex shader.
    let n = f.facing_normal;
    let to_eye = normalize(frame.eye.xyz - f.position_world);
    let to_key = -frame.key.xyz;
    // Sampled 1 mm off the surface along its normal, so a lit face does not shadow itself.
    let visible = key_visibility(f.shadow_clip + f.shadow_offset);
    let key = f.diffuse.x;
    let fill = f.diffuse.y;
    let half_way = normalize(to_key + to_eye);
    // x^s by Schlick's rational approximation, x / (s - s x + x) ("An inexpensive BRDF model for
    // physically-based rendering", 1994): no power per fragment.
    let x = max(dot(n, half_way), 0.0);
    let s = frame.material.y;
    let highlight = select(0.0, x / (s - s * x + x), key > 0.0);
    let light = frame.eye.w + frame.key.w * key * visible + frame.fill.w * fill;
    let shine = frame.material.x * frame.key.w * highlight * visible;
    var out: FragmentOut;
    out.colour = vec4<f32>(clamp(albedo * light + vec3<f32>(shine), vec3<f32>(0.0), vec3<f32>(1.0)), 1.0);
    out.z_camera_bits = bitcast<u32>(f.z_camera);
    return out;
}
