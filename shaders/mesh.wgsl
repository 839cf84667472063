// Lit, instanced solids: Lambert + hemispheric ambient + Blinn-Phong specular.
// Vertex buffer 0: the prototype's mesh; vertex buffer 1: one row per instance.

struct Globals {
    clip_from_world: mat4x4<f32>,
    eye_m: vec4<f32>,
    // Unit vector towards the light (world), w unused.
    to_light: vec4<f32>,
    // x: 1 when the target is an sRGB format (the shader then linearises its output),
    // y: distance at which fog is complete, m.
    params: vec4<f32>,
};

@group(0) @binding(0) var<uniform> globals: Globals;

struct VertexIn {
    @location(0) position_m: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) world_from_shape_0: vec4<f32>,
    @location(3) world_from_shape_1: vec4<f32>,
    @location(4) world_from_shape_2: vec4<f32>,
    @location(5) world_from_shape_3: vec4<f32>,
    @location(6) rgba: vec4<f32>,
};

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world_m: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) rgba: vec4<f32>,
};

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    let world_from_shape = mat4x4<f32>(
        v.world_from_shape_0, v.world_from_shape_1, v.world_from_shape_2, v.world_from_shape_3);
    let world = world_from_shape * vec4<f32>(v.position_m, 1.0);
    var out: VertexOut;
    out.clip = globals.clip_from_world * world;
    out.world_m = world.xyz;
    // Instances are rigid, so the rotation part transforms normals too.
    out.normal = (world_from_shape * vec4<f32>(v.normal, 0.0)).xyz;
    out.rgba = v.rgba;
    return out;
}

@fragment
fn fs_main(f: VertexOut) -> @location(0) vec4<f32> {
    let n = normalize(f.normal);
    let l = globals.to_light.xyz;
    let to_eye = globals.eye_m.xyz - f.world_m;
    let v = normalize(to_eye);
    let h = normalize(l + v);
    let diffuse = max(dot(n, l), 0.0);
    // Sky above, floor bounce below.
    let ambient = mix(0.22, 0.38, 0.5 + 0.5 * n.z);
    let specular = 0.25 * pow(max(dot(n, h), 0.0), 48.0) * step(0.0, dot(n, l));
    var rgb = f.rgba.rgb * (ambient + 0.75 * diffuse) + vec3<f32>(specular);
    let fog = clamp(length(to_eye) / globals.params.y, 0.0, 1.0);
    rgb = mix(rgb, vec3<f32>(0.12, 0.13, 0.15), 0.6 * fog * fog);
    if (globals.params.x > 0.5) {
        rgb = pow(rgb, vec3<f32>(2.2));
    }
    return vec4<f32>(rgb, f.rgba.a);
}
