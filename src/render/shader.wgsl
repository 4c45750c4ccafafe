// simgrasp's scene shader: Lambertian shading with one directional light and an ambient term into
// an RGBA8 target, and the bits of each fragment's camera-frame Z (an f32, metres) into an R32Uint
// target, so depth is read back metric, linear and exact on every backend (GL can neither copy
// depth textures nor render to R32Float).

struct Frame {
    clip_from_camera: mat4x4<f32>,
    camera_from_world: mat4x4<f32>,
    // xyz: direction the light travels, world frame, unit; w: ambient fraction.
    light: vec4<f32>,
};

@group(0) @binding(0) var<uniform> frame: Frame;

struct VertexIn {
    @location(0) position_world: vec3<f32>,
    @location(1) normal_world: vec3<f32>,
    @location(2) colour: vec3<f32>,
};

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) normal_world: vec3<f32>,
    @location(1) colour: vec3<f32>,
    @location(2) z_camera: f32,
};

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    let p_camera = frame.camera_from_world * vec4<f32>(v.position_world, 1.0);
    var out: VertexOut;
    out.clip = frame.clip_from_camera * p_camera;
    out.normal_world = v.normal_world;
    out.colour = v.colour;
    out.z_camera = p_camera.z;
    return out;
}

struct FragmentOut {
    @location(0) colour: vec4<f32>,
    @location(1) z_camera_bits: u32,
};

@fragment
fn fs_main(f: VertexOut) -> FragmentOut {
    let n = normalize(f.normal_world);
    // Two-sided: a face seen from behind is lit like its front.
    let diffuse = abs(dot(n, -frame.light.xyz));
    let ambient = frame.light.w;
    var out: FragmentOut;
    out.colour = vec4<f32>(f.colour * (ambient + (1.0 - ambient) * diffuse), 1.0);
    out.z_camera_bits = bitcast<u32>(f.z_camera);
    return out;
}
