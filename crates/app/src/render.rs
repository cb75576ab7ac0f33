//! The world view's wgpu pipeline: two instanced draws (quads, line segments) from one camera
//! uniform per view, shared by the window (as egui paint callbacks) and by offscreen
//! rendering.
//!
//! Instanced quads rather than egui shapes because a 4000×3200 level of 1,000 obstacles and
//! hundreds of rays is a few kilobytes of instances per frame, uploaded in one write each,
//! where egui would tessellate every shape on the CPU each frame.

use std::sync::Arc;

use glam::Vec2;
use wgpu::util::DeviceExt;

use super::camera::{Camera, CameraUniform};
use super::scene::{Line, Quad, Scene};

const SHADER: &str = include_str!("../../../shaders/world.wgsl");

/// A growable GPU vertex buffer of instances.
struct InstanceBuffer {
    buffer: wgpu::Buffer,
    capacity: usize,
    label: &'static str,
}

impl InstanceBuffer {
    fn new(device: &wgpu::Device, label: &'static str, capacity: usize, stride: usize) -> Self {
        InstanceBuffer {
            buffer: Self::allocate(device, label, capacity * stride),
            capacity,
            label,
        }
    }

    fn allocate(device: &wgpu::Device, label: &str, bytes: usize) -> wgpu::Buffer {
        device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: bytes as u64,
            usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        })
    }

    /// Uploads `items`, growing the buffer to the next power of two if they do not fit.
    fn write<T: bytemuck::Pod>(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, items: &[T]) {
        if items.len() > self.capacity {
            self.capacity = items.len().next_power_of_two();
            self.buffer = Self::allocate(device, self.label, self.capacity * size_of::<T>());
        }
        if !items.is_empty() {
            queue.write_buffer(&self.buffer, 0, bytemuck::cast_slice(items));
        }
    }
}

/// One view's GPU state: its camera and the instances of its last prepared frame.
struct ViewTarget {
    camera_buffer: wgpu::Buffer,
    camera_bind_group: wgpu::BindGroup,
    quads: InstanceBuffer,
    lines: InstanceBuffer,
    /// Instances uploaded by the last `prepare`: quads under, lines, quads over.
    counts: (u32, u32, u32),
}

impl ViewTarget {
    fn new(device: &wgpu::Device, layout: &wgpu::BindGroupLayout) -> ViewTarget {
        let camera_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("world camera"),
            contents: bytemuck::bytes_of(&CameraUniform {
                scale: [1.0; 2],
                offset: [0.0; 2],
                viewport: [1.0; 2],
                pad: [0.0; 2],
            }),
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        });
        let camera_bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("world camera"),
            layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: camera_buffer.as_entire_binding(),
            }],
        });
        ViewTarget {
            camera_buffer,
            camera_bind_group,
            quads: InstanceBuffer::new(device, "world quads", 1024, size_of::<Quad>()),
            lines: InstanceBuffer::new(device, "world lines", 1024, size_of::<Line>()),
            counts: (0, 0, 0),
        }
    }
}

/// Draws [`Scene`]s. Create once per device and target format. Each view drawn in the same
/// frame (a race's split lanes) has buffers of its own, made when first prepared.
pub struct WorldRenderer {
    quad_pipeline: wgpu::RenderPipeline,
    line_pipeline: wgpu::RenderPipeline,
    camera_layout: wgpu::BindGroupLayout,
    views: Vec<ViewTarget>,
}

impl WorldRenderer {
    pub fn new(device: &wgpu::Device, format: wgpu::TextureFormat) -> WorldRenderer {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("world.wgsl"),
            source: wgpu::ShaderSource::Wgsl(SHADER.into()),
        });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("world camera layout"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("world pipeline layout"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = |label, vs, fs, attributes: &[wgpu::VertexAttribute], stride| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(&pipeline_layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some(vs),
                    buffers: &[Some(wgpu::VertexBufferLayout {
                        array_stride: stride as u64,
                        step_mode: wgpu::VertexStepMode::Instance,
                        attributes,
                    })],
                    compilation_options: wgpu::PipelineCompilationOptions::default(),
                },
                primitive: wgpu::PrimitiveState {
                    topology: wgpu::PrimitiveTopology::TriangleStrip,
                    ..Default::default()
                },
                depth_stencil: None,
                multisample: wgpu::MultisampleState::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some(fs),
                    targets: &[Some(wgpu::ColorTargetState {
                        format,
                        blend: Some(wgpu::BlendState::ALPHA_BLENDING),
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                    compilation_options: wgpu::PipelineCompilationOptions::default(),
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let quad_pipeline = pipeline(
            "world quads",
            "vs_quad",
            "fs_quad",
            &wgpu::vertex_attr_array![
                0 => Float32x2, 1 => Float32x2, 2 => Float32, 3 => Float32, 4 => Uint32,
                5 => Float32x4
            ],
            size_of::<Quad>(),
        );
        let line_pipeline = pipeline(
            "world lines",
            "vs_line",
            "fs_line",
            &wgpu::vertex_attr_array![0 => Float32x2, 1 => Float32x2, 2 => Float32, 3 => Float32x4],
            size_of::<Line>(),
        );
        let first = ViewTarget::new(device, &layout);
        WorldRenderer {
            quad_pipeline,
            line_pipeline,
            camera_layout: layout,
            views: vec![first],
        }
    }

    /// Uploads a frame of view `view`: the scene's instances and the camera for a
    /// `viewport` of physical pixels.
    pub fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        view: usize,
        scene: &Scene,
        camera: &Camera,
        viewport: Vec2,
    ) {
        while self.views.len() <= view {
            self.views
                .push(ViewTarget::new(device, &self.camera_layout));
        }
        let target = &mut self.views[view];
        queue.write_buffer(
            &target.camera_buffer,
            0,
            bytemuck::bytes_of(&camera.uniform(viewport)),
        );
        let quads: Vec<Quad> = scene.under.iter().chain(&scene.over).copied().collect();
        target.quads.write(device, queue, &quads);
        target.lines.write(device, queue, &scene.lines);
        target.counts = (
            scene.under.len() as u32,
            scene.lines.len() as u32,
            scene.over.len() as u32,
        );
    }

    /// Draws view `view`'s prepared frame into `pass` (its viewport already set to the
    /// view); nothing for a view never prepared.
    pub fn paint(&self, pass: &mut wgpu::RenderPass<'_>, view: usize) {
        let Some(target) = self.views.get(view) else {
            return;
        };
        let (under, lines, over) = target.counts;
        pass.set_bind_group(0, &target.camera_bind_group, &[]);
        pass.set_pipeline(&self.quad_pipeline);
        pass.set_vertex_buffer(0, target.quads.buffer.slice(..));
        pass.draw(0..4, 0..under);
        if lines > 0 {
            pass.set_pipeline(&self.line_pipeline);
            pass.set_vertex_buffer(0, target.lines.buffer.slice(..));
            pass.draw(0..4, 0..lines);
        }
        if over > 0 {
            pass.set_pipeline(&self.quad_pipeline);
            pass.set_vertex_buffer(0, target.quads.buffer.slice(..));
            pass.draw(0..4, under..under + over);
        }
    }
}

/// The world view as an egui paint callback (the `custom3d_wgpu` pattern): the frame's
/// scene and camera travel with the callback, the [`WorldRenderer`] lives in egui-wgpu's
/// callback resources.
pub struct WorldCallback {
    pub scene: Arc<Scene>,
    pub camera: Camera,
    /// The callback's rect in physical pixels (the camera's screen units).
    pub viewport_px: Vec2,
    /// Which of the frame's world views this is (0, or a race's lane).
    pub view: usize,
}

impl egui_wgpu::CallbackTrait for WorldCallback {
    fn prepare(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        _screen: &egui_wgpu::ScreenDescriptor,
        _encoder: &mut wgpu::CommandEncoder,
        resources: &mut egui_wgpu::CallbackResources,
    ) -> Vec<wgpu::CommandBuffer> {
        if let Some(renderer) = resources.get_mut::<WorldRenderer>() {
            renderer.prepare(
                device,
                queue,
                self.view,
                &self.scene,
                &self.camera,
                self.viewport_px,
            );
        }
        Vec::new()
    }

    fn paint(
        &self,
        _info: egui::PaintCallbackInfo,
        pass: &mut wgpu::RenderPass<'static>,
        resources: &egui_wgpu::CallbackResources,
    ) {
        if let Some(renderer) = resources.get::<WorldRenderer>() {
            renderer.paint(pass, self.view);
        }
    }
}
