// Unlit coloured line segments (ground grid, face line, head-tail line).

struct Globals {
    clip_from_world: mat4x4<f32>,
    eye_m: vec4<f32>,
    to_light: vec4<f32>,
    params: vec4<f32>,
};

@group(0) @binding(0) var<uniform> globals: Globals;

struct VertexIn {
    @location(0) position_m: vec3<f32>,
    @location(1) rgba: vec4<f32>,
};

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) rgba: vec4<f32>,
};

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    var out: VertexOut;
    out.clip = globals.clip_from_world * vec4<f32>(v.position_m, 1.0);
    out.rgba = v.rgba;
    return out;
}

@fragment
fn fs_main(f: VertexOut) -> @location(0) vec4<f32> {
    var rgb = f.rgba.rgb;
    if (globals.params.x > 0.5) {
        rgb = pow(rgb, vec3<f32>(2.2));
    }
    return vec4<f32>(rgb, f.rgba.a);
}
