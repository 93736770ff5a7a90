// TOC Studio scene shader: background gradient, floor with grid, heatmap overlay,
// lit instanced primitives (opaque and translucent), and the shadow-map depth pass.
// All lighting is computed in linear light; the target is sRGB unless `params.x` asks the
// shader to encode (for a non-sRGB target).

struct Globals {
    view_proj: mat4x4<f32>,
    light_view_proj: mat4x4<f32>,
    // xyz: camera position.
    eye: vec4<f32>,
    // xyz: unit direction toward the key light; w: shadow strength (0..1).
    light_dir: vec4<f32>,
    // rgb: key light colour (linear, premultiplied by intensity).
    key_color: vec4<f32>,
    sky_color: vec4<f32>,
    ground_color: vec4<f32>,
    // Floor rectangle: x0, y0, x1, y1 (metres).
    floor_rect: vec4<f32>,
    floor_color: vec4<f32>,
    grid_color: vec4<f32>,
    bg_top: vec4<f32>,
    bg_bottom: vec4<f32>,
    // Heatmap rectangle: x0, y0, x1, y1 (metres).
    heat_rect: vec4<f32>,
    // Heatmap: nx, ny, opacity, unused.
    heat_params: vec4<f32>,
    // viewport width, height (pixels), 1 / shadow map size, unused.
    viewport: vec4<f32>,
    // x: 1 = encode sRGB in the shader (non-sRGB target).
    params: vec4<f32>,
};

@group(0) @binding(0) var<uniform> g: Globals;
@group(0) @binding(1) var shadow_map: texture_depth_2d;
@group(0) @binding(2) var shadow_sampler: sampler_comparison;

@group(1) @binding(0) var heat_tex: texture_2d<f32>;
@group(1) @binding(1) var heat_sampler: sampler;

// ---------------------------------------------------------------- helpers

fn encode_output(c: vec3<f32>) -> vec3<f32> {
    if (g.params.x > 0.5) {
        let lo = c * 12.92;
        let hi = 1.055 * pow(max(c, vec3<f32>(0.0)), vec3<f32>(1.0 / 2.4)) - 0.055;
        return select(hi, lo, c <= vec3<f32>(0.0031308));
    }
    return c;
}

// Soft shadow: 2×2 taps of a bilinear comparison, one texel apart (a 4×4-texel PCF
// footprint at a quarter of the cost of 9 taps on a CPU rasterizer). 1 = fully lit.
fn shadow_factor(world: vec3<f32>, normal: vec3<f32>) -> f32 {
    let texel = g.viewport.z;
    // Normal offset against acne on surfaces at grazing light angles.
    let p = world + normal * 0.012;
    let clip = g.light_view_proj * vec4<f32>(p, 1.0);
    let ndc = clip.xyz / clip.w;
    let uv = vec2<f32>(ndc.x * 0.5 + 0.5, 0.5 - ndc.y * 0.5);
    var lit = 0.0;
    for (var dy = -1; dy <= 1; dy = dy + 2) {
        for (var dx = -1; dx <= 1; dx = dx + 2) {
            let o = vec2<f32>(f32(dx), f32(dy)) * texel;
            lit = lit + textureSampleCompareLevel(shadow_map, shadow_sampler, uv + o, ndc.z - 0.0015);
        }
    }
    lit = lit * 0.25;
    let inside = all(uv >= vec2<f32>(0.0)) && all(uv <= vec2<f32>(1.0)) && ndc.z <= 1.0;
    let s = select(1.0, lit, inside);
    return mix(1.0, s, g.light_dir.w);
}

fn hemi(n: vec3<f32>) -> vec3<f32> {
    return mix(g.ground_color.rgb, g.sky_color.rgb, n.z * 0.5 + 0.5);
}

// Key (diffuse + a faint specular) with shadow, hemispheric ambient, rim.
fn shade(base: vec3<f32>, n: vec3<f32>, world: vec3<f32>, shadowed: bool) -> vec3<f32> {
    let l = g.light_dir.xyz;
    let v = normalize(g.eye.xyz - world);
    let ndl = max(dot(n, l), 0.0);
    var sh = 1.0;
    if (shadowed && ndl > 0.0) {
        sh = shadow_factor(world, n);
    }
    let h = normalize(l + v);
    let spec = pow(max(dot(n, h), 0.0), 48.0) * 0.12 * sh * step(0.0, ndl);
    let rim = pow(1.0 - max(dot(n, v), 0.0), 3.0) * 0.18;
    let diffuse = base * (hemi(n) + g.key_color.rgb * ndl * sh);
    return diffuse + g.key_color.rgb * spec + g.sky_color.rgb * rim;
}

// ---------------------------------------------------------------- instanced primitives

struct VertexIn {
    @location(0) pos: vec4<f32>,
    @location(1) normal: vec4<f32>,
};

struct InstanceIn {
    @location(2) m0: vec4<f32>,
    @location(3) m1: vec4<f32>,
    @location(4) m2: vec4<f32>,
    @location(5) m3: vec4<f32>,
    // xyz: scale of the unit mesh; w: capsule half height (shift of the cap vertices).
    @location(6) scale: vec4<f32>,
    // Linear rgb, straight alpha.
    @location(7) color: vec4<f32>,
};

struct MeshOut {
    // Invariant: the translucent depth pre-pass and colour pass must produce equal depths.
    @builtin(position) @invariant clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec4<f32>,
};

fn instance_world(v: VertexIn, inst: InstanceIn) -> vec3<f32> {
    let model = mat4x4<f32>(inst.m0, inst.m1, inst.m2, inst.m3);
    let local = v.pos.xyz * inst.scale.xyz + vec3<f32>(0.0, 0.0, v.pos.w * inst.scale.w);
    return (model * vec4<f32>(local, 1.0)).xyz;
}

@vertex
fn vs_mesh(v: VertexIn, inst: InstanceIn) -> MeshOut {
    let model = mat4x4<f32>(inst.m0, inst.m1, inst.m2, inst.m3);
    let world = instance_world(v, inst);
    // Normals transform by the inverse scale (the pose part is a pure rotation).
    let n_local = v.normal.xyz / inst.scale.xyz;
    var out: MeshOut;
    out.clip = g.view_proj * vec4<f32>(world, 1.0);
    out.world = world;
    out.normal = normalize((model * vec4<f32>(n_local, 0.0)).xyz);
    out.color = inst.color;
    return out;
}

@fragment
fn fs_opaque(in: MeshOut) -> @location(0) vec4<f32> {
    let n = normalize(in.normal);
    let c = shade(in.color.rgb, n, in.world, true);
    return vec4<f32>(encode_output(c), 1.0);
}

@fragment
fn fs_translucent(in: MeshOut) -> @location(0) vec4<f32> {
    let n = normalize(in.normal);
    let v = normalize(g.eye.xyz - in.world);
    let c = shade(in.color.rgb, n, in.world, false);
    // Silhouettes of a ghost stay visible: opacity grows toward grazing angles.
    let fres = pow(1.0 - abs(dot(n, v)), 2.0);
    let a = clamp(in.color.a + (1.0 - in.color.a) * fres * 0.6, 0.0, 1.0);
    return vec4<f32>(encode_output(c), a);
}

@vertex
fn vs_shadow(v: VertexIn, inst: InstanceIn) -> @builtin(position) vec4<f32> {
    return g.light_view_proj * vec4<f32>(instance_world(v, inst), 1.0);
}

// ---------------------------------------------------------------- background

struct BgOut {
    @builtin(position) clip: vec4<f32>,
};

@vertex
fn vs_background(@builtin(vertex_index) i: u32) -> BgOut {
    // One triangle covering the screen.
    let x = f32((i << 1u) & 2u) * 2.0 - 1.0;
    let y = f32(i & 2u) * 2.0 - 1.0;
    var out: BgOut;
    out.clip = vec4<f32>(x, y, 1.0, 1.0);
    return out;
}

@fragment
fn fs_background(in: BgOut) -> @location(0) vec4<f32> {
    let t = clamp(in.clip.y / g.viewport.y, 0.0, 1.0);
    let c = mix(g.bg_top.rgb, g.bg_bottom.rgb, t);
    return vec4<f32>(encode_output(c), 1.0);
}

// ---------------------------------------------------------------- floor and heatmap

struct FloorOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
};

fn rect_corner(r: vec4<f32>, i: u32, z: f32) -> vec3<f32> {
    // Two counter-clockwise triangles (seen from above): 0 1 2, 0 2 3.
    var idx = array<u32, 6>(0u, 1u, 2u, 0u, 2u, 3u);
    let k = idx[i];
    let x = select(r.x, r.z, k == 1u || k == 2u);
    let y = select(r.y, r.w, k >= 2u);
    return vec3<f32>(x, y, z);
}

@vertex
fn vs_floor(@builtin(vertex_index) i: u32) -> FloorOut {
    let p = rect_corner(g.floor_rect, i, 0.0);
    var out: FloorOut;
    out.clip = g.view_proj * vec4<f32>(p, 1.0);
    out.world = p;
    return out;
}

// Coverage of lines every `spacing` metres, `width` pixels wide, anti-aliased.
fn grid_lines(xy: vec2<f32>, spacing: f32, width: f32) -> f32 {
    let c = xy / spacing;
    let d = abs(fract(c - 0.5) - 0.5) / max(fwidth(c), vec2<f32>(1e-6));
    let line = 1.0 - min(min(d.x, d.y) / width, 1.0);
    return line;
}

@fragment
fn fs_floor(in: FloorOut) -> @location(0) vec4<f32> {
    let n = vec3<f32>(0.0, 0.0, 1.0);
    let minor = grid_lines(in.world.xy, 0.5, 1.0);
    let major = grid_lines(in.world.xy, 1.0, 1.5);
    let grid = max(minor * 0.45, major);
    let base = mix(g.floor_color.rgb, g.grid_color.rgb, grid);
    let l = g.light_dir.xyz;
    let sh = shadow_factor(in.world, n);
    let c = base * (hemi(n) + g.key_color.rgb * max(l.z, 0.0) * sh);
    return vec4<f32>(encode_output(c), 1.0);
}

struct HeatOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) uv: vec2<f32>,
};

@vertex
fn vs_heatmap(@builtin(vertex_index) i: u32) -> HeatOut {
    let r = g.heat_rect;
    let p = rect_corner(r, i, 0.004);
    var out: HeatOut;
    out.clip = g.view_proj * vec4<f32>(p, 1.0);
    out.world = p;
    // Texture row 0 is the cell row at y = y0.
    out.uv = vec2<f32>((p.x - r.x) / (r.z - r.x), (p.y - r.y) / (r.w - r.y));
    return out;
}

@fragment
fn fs_heatmap(in: HeatOut) -> @location(0) vec4<f32> {
    let texel = textureSample(heat_tex, heat_sampler, in.uv);
    // Thin darker cell borders once cells are a few pixels wide.
    let cells = in.uv * g.heat_params.xy;
    let d = abs(fract(cells - 0.5) - 0.5) / max(fwidth(cells), vec2<f32>(1e-6));
    let px = fwidth(cells);
    let visible = 1.0 - smoothstep(0.12, 0.25, max(px.x, px.y));
    let border = (1.0 - min(min(d.x, d.y), 1.0)) * visible * 0.35;
    let n = vec3<f32>(0.0, 0.0, 1.0);
    let sh = shadow_factor(in.world, n);
    let lit = 0.72 + 0.28 * sh;
    let c = texel.rgb * (1.0 - border) * lit;
    // NaN cells (alpha 0 in the texture) stay transparent.
    if (texel.a < 0.5) {
        discard;
    }
    return vec4<f32>(encode_output(c), g.heat_params.z);
}
