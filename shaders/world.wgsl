// The world view: instanced quads (floor, walls, obstacles, target, drone, hit marks) and
// instanced line segments (lidar rays, trail, A* path), both from one camera.
//
// World coordinates are pixels of the simulation with y pointing down, like the screen.
// Colours are written as given: egui-wgpu renders into a non-sRGB (gamma) target, so the
// palette in `crates/app/src/scene.rs` is what lands in the framebuffer.

struct Camera {
    // clip = world * scale + offset
    scale: vec2<f32>,
    offset: vec2<f32>,
    // Size of the viewport in physical pixels (line widths and minimum marker sizes).
    viewport: vec2<f32>,
    _pad: vec2<f32>,
};

@group(0) @binding(0) var<uniform> camera: Camera;

const SHAPE_RECT: u32 = 0u;
const SHAPE_DISC: u32 = 1u;
const SHAPE_DRONE: u32 = 2u;
const SHAPE_TARGET: u32 = 3u;

struct QuadInstance {
    @location(0) center: vec2<f32>,
    @location(1) half_size: vec2<f32>,
    // Radians; 0 faces +x, positive turns counter-clockwise on screen (the sim's heading).
    @location(2) angle: f32,
    // Smallest half size in physical pixels, so marks stay visible when zoomed out.
    @location(3) min_half_px: f32,
    @location(4) shape: u32,
    @location(5) color: vec4<f32>,
};

struct QuadVarying {
    @builtin(position) position: vec4<f32>,
    // The quad's own frame, -1..1 on both axes; +x is the heading.
    @location(0) local: vec2<f32>,
    @location(1) @interpolate(flat) shape: u32,
    @location(2) color: vec4<f32>,
};

// Triangle-strip corner `index` of the unit square: (-1,-1), (1,-1), (-1,1), (1,1).
fn corner(index: u32) -> vec2<f32> {
    return vec2<f32>(f32(index & 1u) * 2.0 - 1.0, f32((index >> 1u) & 1u) * 2.0 - 1.0);
}

fn world_to_clip(p: vec2<f32>) -> vec4<f32> {
    return vec4<f32>(p * camera.scale + camera.offset, 0.0, 1.0);
}

@vertex
fn vs_quad(@builtin(vertex_index) vertex: u32, quad: QuadInstance) -> QuadVarying {
    let uv = corner(vertex);
    // World units per physical pixel along x (the camera is isotropic).
    let units_per_px = 2.0 / (abs(camera.scale.x) * camera.viewport.x);
    let half = max(quad.half_size, vec2<f32>(quad.min_half_px * units_per_px));
    let c = cos(quad.angle);
    let s = sin(quad.angle);
    // Forward is (c, -s) with y down; the quad's local +y is the drone's right, (s, c).
    let local = uv * half;
    let world = quad.center + vec2<f32>(local.x * c + local.y * s, -local.x * s + local.y * c);
    var out: QuadVarying;
    out.position = world_to_clip(world);
    out.local = uv;
    out.shape = quad.shape;
    out.color = quad.color;
    return out;
}

@fragment
fn fs_quad(in: QuadVarying) -> @location(0) vec4<f32> {
    let r = length(in.local);
    var color = in.color;
    switch in.shape {
        case SHAPE_DISC: {
            if r > 1.0 {
                discard;
            }
        }
        case SHAPE_TARGET: {
            // A bullseye: centre disc and an outer ring.
            if r > 1.0 || (r > 0.45 && r < 0.7) {
                discard;
            }
        }
        case SHAPE_DRONE: {
            // A quadrotor seen from above: four rotors on the diagonals, a round body and a
            // nose wedge on the heading.
            let rotor = min(
                min(length(in.local - vec2<f32>(0.58, 0.58)), length(in.local - vec2<f32>(0.58, -0.58))),
                min(length(in.local - vec2<f32>(-0.58, 0.58)), length(in.local - vec2<f32>(-0.58, -0.58))),
            );
            let arm = min(abs(in.local.x - in.local.y), abs(in.local.x + in.local.y)) < 0.16 && r < 0.8;
            let body = r < 0.42;
            // The wedge spans the front half, widest at the body's edge.
            let nose = in.local.x > 0.12 && abs(in.local.y) < (1.0 - in.local.x) * 0.38;
            if nose {
                color = vec4<f32>(1.0, 1.0, 1.0, color.a);
            } else if rotor < 0.4 {
                color = vec4<f32>(color.rgb * 0.7, color.a);
            } else if !(body || arm) {
                discard;
            }
        }
        default: {}
    }
    return color;
}

struct LineInstance {
    @location(0) start: vec2<f32>,
    @location(1) end: vec2<f32>,
    // Physical pixels.
    @location(2) width_px: f32,
    @location(3) color: vec4<f32>,
};

struct LineVarying {
    @builtin(position) position: vec4<f32>,
    @location(0) color: vec4<f32>,
};

@vertex
fn vs_line(@builtin(vertex_index) vertex: u32, line: LineInstance) -> LineVarying {
    let uv = corner(vertex);
    let a = world_to_clip(line.start).xy;
    let b = world_to_clip(line.end).xy;
    // Widen in pixel space so a ray is as thick at every zoom.
    let to_px = camera.viewport * 0.5;
    let dir_px = (b - a) * to_px;
    let len = length(dir_px);
    var normal_px = vec2<f32>(0.0, 1.0);
    if len > 1e-6 {
        normal_px = vec2<f32>(-dir_px.y, dir_px.x) / len;
    }
    let along = select(a, b, uv.x > 0.0);
    let offset = normal_px * (uv.y * line.width_px * 0.5) / to_px;
    var out: LineVarying;
    out.position = vec4<f32>(along + offset, 0.0, 1.0);
    out.color = line.color;
    return out;
}

@fragment
fn fs_line(in: LineVarying) -> @location(0) vec4<f32> {
    return in.color;
}
