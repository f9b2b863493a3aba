//! Compute pipelines that share one descriptor set (every binding of a schedule) and one
//! 16-byte push-constant block; the WGSL declarations of the bindings are generated here, so the
//! binding numbers have one definition.

use super::shader::{self, Target};
use super::{vk_err, Buffer, Gpu, Table};
use crate::{Error, Result};
use ash::vk;
use std::ffi::CString;

/// Bytes of push constants every kernel gets (`Push` in shaders/shared/types.wgsl).
pub const PUSH_BYTES: u32 = 16;

/// lavapipe's maxPerStageDescriptorStorageBuffers; the schedule stays within it (and the
/// device's own limit is checked too).
pub const MAX_BINDINGS: usize = 32;

/// Storage buffers one stage may bind on `gpu`: the device's per-stage and per-set limits,
/// and at most `MAX_BINDINGS`.
pub fn storage_buffer_limit(gpu: &Gpu) -> usize {
    let l = &gpu.limits;
    (l.max_per_stage_descriptor_storage_buffers as usize)
        .min(l.max_descriptor_set_storage_buffers as usize)
        .min(MAX_BINDINGS)
}

/// One binding of the descriptor set: its WGSL name and type, and what kind of resource it is.
#[derive(Clone, Copy, Debug)]
pub struct Binding {
    /// The WGSL variable's name.
    pub name: &'static str,
    /// The WGSL type: of a storage buffer's contents, e.g. `array<vec4<f32>>`, or a table's
    /// storage image, `texture_storage_2d<rgba32uint, read>` or its `_array` form.
    pub ty: &'static str,
    /// What kind of resource it binds.
    pub kind: BindingKind,
}

/// The kind of resource a binding holds (which sets its descriptor type).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BindingKind {
    /// A storage buffer the shaders only read.
    ReadOnly,
    /// A storage buffer the shaders write.
    ReadWrite,
    /// A read-only `Table` (a storage image).
    Table,
    /// A top-level acceleration structure (`SceneAccel`), for ray queries.
    AccelerationStructure,
}

impl BindingKind {
    fn descriptor_type(self) -> vk::DescriptorType {
        match self {
            BindingKind::ReadOnly | BindingKind::ReadWrite => vk::DescriptorType::STORAGE_BUFFER,
            BindingKind::Table => vk::DescriptorType::STORAGE_IMAGE,
            BindingKind::AccelerationStructure => vk::DescriptorType::ACCELERATION_STRUCTURE_KHR,
        }
    }
}

/// What a binding points at.
pub enum Resource<'a> {
    /// A storage buffer.
    Buffer(&'a Buffer),
    /// A table (a storage image).
    Table(&'a Table),
    /// A top-level acceleration structure.
    AccelerationStructure(vk::AccelerationStructureKHR),
}

/// The bindings of a schedule, numbered in order, and the descriptor set that holds them.
pub struct BindingTable {
    /// The bindings, binding i as element i.
    pub bindings: Vec<Binding>,
    device: ash::Device,
    set_layout: vk::DescriptorSetLayout,
    pool: vk::DescriptorPool,
    /// The descriptor set every kernel binds (set 0).
    pub set: vk::DescriptorSet,
    /// The pipeline layout every kernel shares: the set and the push constants.
    pub layout: vk::PipelineLayout,
}

impl BindingTable {
    /// Makes the set layout, descriptor set and pipeline layout for `bindings`, numbered in
    /// order; an error past the device's (or `MAX_BINDINGS`') storage buffer or image limits.
    pub fn new(gpu: &Gpu, bindings: Vec<Binding>) -> Result<BindingTable> {
        let count = |t| {
            bindings
                .iter()
                .filter(|b| b.kind.descriptor_type() == t)
                .count()
        };
        let buffers = count(vk::DescriptorType::STORAGE_BUFFER);
        let tables = count(vk::DescriptorType::STORAGE_IMAGE);
        let structures = count(vk::DescriptorType::ACCELERATION_STRUCTURE_KHR);
        let limit = storage_buffer_limit(gpu);
        if buffers > limit {
            return Err(Error::Vulkan(format!(
                "{buffers} storage buffers in one stage; the device allows {limit} (its \
                 per-stage and per-set limits, kept at most {MAX_BINDINGS})"
            )));
        }
        let image_limit = gpu.limits.max_per_stage_descriptor_storage_images as usize;
        if tables > image_limit {
            return Err(Error::Vulkan(format!(
                "{tables} storage images in one stage; the device allows {image_limit}"
            )));
        }
        let device = &gpu.device;
        let layout_bindings: Vec<_> = bindings
            .iter()
            .enumerate()
            .map(|(i, b)| {
                vk::DescriptorSetLayoutBinding::default()
                    .binding(i as u32)
                    .descriptor_type(b.kind.descriptor_type())
                    .descriptor_count(1)
                    .stage_flags(vk::ShaderStageFlags::COMPUTE)
            })
            .collect();
        // Made step by step into the table, whose drop destroys what was made (a null handle
        // is nothing to destroy) when a later step fails.
        let mut table = BindingTable {
            bindings,
            device: device.clone(),
            set_layout: vk::DescriptorSetLayout::null(),
            pool: vk::DescriptorPool::null(),
            set: vk::DescriptorSet::null(),
            layout: vk::PipelineLayout::null(),
        };
        // SAFETY: the device is live (`gpu` holds it) and the create info's bindings outlive
        // the call.
        table.set_layout = unsafe {
            device.create_descriptor_set_layout(
                &vk::DescriptorSetLayoutCreateInfo::default().bindings(&layout_bindings),
                None,
            )
        }
        .map_err(vk_err("vkCreateDescriptorSetLayout"))?;
        let sizes = pool_sizes(buffers, tables, structures);
        // SAFETY: the device is live and the pool sizes outlive the call.
        table.pool = unsafe {
            device.create_descriptor_pool(
                &vk::DescriptorPoolCreateInfo::default()
                    .max_sets(1)
                    .pool_sizes(&sizes),
                None,
            )
        }
        .map_err(vk_err("vkCreateDescriptorPool"))?;
        let layouts = [table.set_layout];
        // SAFETY: the pool has room for the one set of this layout (its sizes count every
        // binding by type), both the device's.
        table.set = unsafe {
            device.allocate_descriptor_sets(
                &vk::DescriptorSetAllocateInfo::default()
                    .descriptor_pool(table.pool)
                    .set_layouts(&layouts),
            )
        }
        .map_err(vk_err("vkAllocateDescriptorSets"))?[0];
        let push = [vk::PushConstantRange::default()
            .stage_flags(vk::ShaderStageFlags::COMPUTE)
            .size(PUSH_BYTES)];
        // SAFETY: the set layout is live, and the push range within the 128 bytes of
        // maxPushConstantsSize every device has.
        table.layout = unsafe {
            device.create_pipeline_layout(
                &vk::PipelineLayoutCreateInfo::default()
                    .set_layouts(&layouts)
                    .push_constant_ranges(&push),
                None,
            )
        }
        .map_err(vk_err("vkCreatePipelineLayout"))?;
        Ok(table)
    }

    /// Points every binding at its resource (`resources` in binding order).
    pub fn bind(&self, resources: &[Resource]) {
        assert_eq!(
            resources.len(),
            self.bindings.len(),
            "one resource per binding"
        );
        let buffer_infos: Vec<[vk::DescriptorBufferInfo; 1]> = resources
            .iter()
            .map(|r| match r {
                Resource::Buffer(b) => [vk::DescriptorBufferInfo::default()
                    .buffer(b.raw)
                    .range(vk::WHOLE_SIZE)],
                _ => [vk::DescriptorBufferInfo::default()],
            })
            .collect();
        let image_infos: Vec<[vk::DescriptorImageInfo; 1]> = resources
            .iter()
            .map(|r| match r {
                Resource::Table(t) => [vk::DescriptorImageInfo::default()
                    .image_view(t.view)
                    .image_layout(vk::ImageLayout::GENERAL)],
                _ => [vk::DescriptorImageInfo::default()],
            })
            .collect();
        let structures: Vec<[vk::AccelerationStructureKHR; 1]> = resources
            .iter()
            .map(|r| match r {
                Resource::AccelerationStructure(a) => [*a],
                _ => [vk::AccelerationStructureKHR::null()],
            })
            .collect();
        let mut structure_writes: Vec<vk::WriteDescriptorSetAccelerationStructureKHR> = structures
            .iter()
            .map(|a| {
                vk::WriteDescriptorSetAccelerationStructureKHR::default().acceleration_structures(a)
            })
            .collect();
        let writes: Vec<_> = resources
            .iter()
            .zip(&self.bindings)
            .zip(structure_writes.iter_mut())
            .enumerate()
            .map(|(i, ((r, b), structure))| {
                let write = vk::WriteDescriptorSet::default()
                    .dst_set(self.set)
                    .dst_binding(i as u32)
                    .descriptor_type(b.kind.descriptor_type());
                match r {
                    Resource::Buffer(_) => {
                        assert_ne!(
                            b.kind,
                            BindingKind::Table,
                            "binding '{}' is a table",
                            b.name
                        );
                        write.buffer_info(&buffer_infos[i])
                    }
                    Resource::Table(_) => {
                        assert_eq!(
                            b.kind,
                            BindingKind::Table,
                            "binding '{}' is a buffer",
                            b.name
                        );
                        write.image_info(&image_infos[i])
                    }
                    Resource::AccelerationStructure(_) => {
                        assert_eq!(
                            b.kind,
                            BindingKind::AccelerationStructure,
                            "binding '{}' is not an acceleration structure",
                            b.name
                        );
                        write.descriptor_count(1).push_next(structure)
                    }
                }
            })
            .collect();
        // SAFETY: each write's info (buffer, image or acceleration structure, checked against
        // the binding's kind above) lives in the vectors above, which outlive the call; the
        // resources are live (borrowed by `resources`); the set is not in use by pending work
        // (a schedule binds before it submits).
        unsafe { self.device.update_descriptor_sets(&writes, &[]) };
    }
}

/// The descriptor pool of one set of `buffers` storage buffers, `tables` storage images and
/// `structures` acceleration structures.
fn pool_sizes(buffers: usize, tables: usize, structures: usize) -> Vec<vk::DescriptorPoolSize> {
    let mut sizes = vec![
        vk::DescriptorPoolSize {
            ty: vk::DescriptorType::STORAGE_BUFFER,
            descriptor_count: buffers.max(1) as u32,
        },
        vk::DescriptorPoolSize {
            ty: vk::DescriptorType::STORAGE_IMAGE,
            descriptor_count: tables.max(1) as u32,
        },
    ];
    if structures > 0 {
        sizes.push(vk::DescriptorPoolSize {
            ty: vk::DescriptorType::ACCELERATION_STRUCTURE_KHR,
            descriptor_count: structures as u32,
        });
    }
    sizes
}

/// WGSL for `bindings` numbered in order, and the push constants.
pub fn declarations(bindings: &[Binding]) -> String {
    let mut s = String::from("// Generated from the Rust binding table (src/gpu/pipeline.rs).\n");
    for (i, b) in bindings.iter().enumerate() {
        let decl = match b.kind {
            BindingKind::ReadOnly => format!("var<storage, read> {}: {}", b.name, b.ty),
            BindingKind::ReadWrite => format!("var<storage, read_write> {}: {}", b.name, b.ty),
            BindingKind::Table | BindingKind::AccelerationStructure => {
                format!("var {}: {}", b.name, b.ty)
            }
        };
        s.push_str(&format!("@group(0) @binding({i}) {decl};\n"));
    }
    s.push_str("var<immediate> push: Push;\n");
    s
}

impl Drop for BindingTable {
    fn drop(&mut self) {
        // SAFETY: the objects are this table's own (or null, which destroys nothing), and no
        // pending work uses them (their owners wait for the device before dropping); the set
        // goes with its pool.
        unsafe {
            self.device.destroy_pipeline_layout(self.layout, None);
            self.device.destroy_descriptor_pool(self.pool, None);
            self.device
                .destroy_descriptor_set_layout(self.set_layout, None);
        }
    }
}

/// One compute pipeline: a stage's entry point compiled for this device.
pub struct Kernel {
    /// The stage's entry point name.
    pub name: &'static str,
    /// The compute pipeline.
    pub pipeline: vk::Pipeline,
    device: ash::Device,
}

impl Kernel {
    /// Compiles stage `name` after `prelude` (the table's declarations and generated constants).
    pub fn new(
        gpu: &Gpu,
        table: &BindingTable,
        prelude: &str,
        name: &'static str,
        overrides: &[(&str, f64)],
    ) -> Result<Kernel> {
        let (spv, _) = Kernel::spirv(gpu, prelude, name, overrides)?;
        Kernel::from_spirv(gpu, table, name, &spv)
    }

    /// Stage `name` after `prelude` as SPIR-V for this device (naga's part of `new`), with
    /// its size once inlined (`shader::inlined_size`), which the driver's compile time follows.
    pub fn spirv(
        gpu: &Gpu,
        prelude: &str,
        name: &str,
        overrides: &[(&str, f64)],
    ) -> Result<(Vec<u32>, usize)> {
        let target = Target {
            int64_atomics: gpu.int64_atomics,
            zero_init_workgroup_memory: gpu.zero_init_workgroup_memory,
        };
        let src = shader::compose(name, prelude)?;
        shader::compile_with_cost(name, &src, target, overrides)
    }

    /// The pipeline of entry point `name` in `spv` (the driver's part of `new`).
    pub fn from_spirv(
        gpu: &Gpu,
        table: &BindingTable,
        name: &'static str,
        spv: &[u32],
    ) -> Result<Kernel> {
        let device = &gpu.device;
        // SAFETY: `spv` is whole SPIR-V words from naga, for this device's features (`spirv`).
        let module = unsafe {
            device.create_shader_module(&vk::ShaderModuleCreateInfo::default().code(spv), None)
        }
        .map_err(|r| vk_err(&format!("vkCreateShaderModule ({name})"))(r))?;
        let entry = CString::new(name).expect("entry point name");
        let stage = vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::COMPUTE)
            .module(module)
            .name(&entry);
        let info = [vk::ComputePipelineCreateInfo::default()
            .stage(stage)
            .layout(table.layout)];
        // SAFETY: the module, entry name and layout outlive the call; the pipeline cache is
        // internally synchronised, so threads may make pipelines at once.
        let result = unsafe { device.create_compute_pipelines(gpu.pipeline_cache, &info, None) };
        // SAFETY: a module may go once its pipelines are made.
        unsafe { device.destroy_shader_module(module, None) };
        let pipeline =
            result.map_err(|(_, r)| vk_err(&format!("vkCreateComputePipelines ({name})"))(r))?[0];
        Ok(Kernel {
            name,
            pipeline,
            device: device.clone(),
        })
    }
}

impl Drop for Kernel {
    fn drop(&mut self) {
        // SAFETY: the pipeline is this kernel's own, and no pending work uses it (its owner
        // waits for the device first).
        unsafe { self.device.destroy_pipeline(self.pipeline, None) };
    }
}

/// Zero-workgroup dispatches of new pipelines, each submitted as soon as its pipeline exists:
/// drivers that compile a pipeline at its first dispatch (`Profile::compiles_at_first_dispatch`)
/// compile it then, beside the making of the next one. Elsewhere it dispatches nothing.
pub struct WarmUp<'a> {
    gpu: &'a Gpu,
    table: &'a BindingTable,
    command_buffers: Vec<vk::CommandBuffer>,
}

impl<'a> WarmUp<'a> {
    /// No dispatches yet; the pipelines bind `table`.
    pub fn new(gpu: &'a Gpu, table: &'a BindingTable) -> WarmUp<'a> {
        WarmUp {
            gpu,
            table,
            command_buffers: Vec::new(),
        }
    }

    /// Submits a zero-workgroup dispatch of `kernel` (not waited for: see `wait`), where the
    /// driver compiles at the first dispatch.
    pub fn dispatch(&mut self, kernel: &Kernel) -> Result<()> {
        let (gpu, device) = (self.gpu, &self.gpu.device);
        if !gpu.profile().compiles_at_first_dispatch() {
            return Ok(());
        }
        let cb = gpu.allocate_command_buffer()?;
        self.command_buffers.push(cb);
        let err =
            |call: &'static str| move |r| vk_err(&format!("{call} (compiling {})", kernel.name))(r);
        // SAFETY: `cb` is fresh from the pool; the pipeline, set and layout are live and
        // match (the kernel was made with this table); the push constants are PUSH_BYTES, the
        // layout's range. The set's descriptors may not all be written yet, which the spec
        // does not allow even for a dispatch of no workgroups: this runs only where the
        // driver's profile asks for it (lavapipe, which reads no descriptor without a
        // workgroup). The command buffer stays allocated until `wait` has waited for it.
        unsafe {
            device
                .begin_command_buffer(
                    cb,
                    &vk::CommandBufferBeginInfo::default()
                        .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT),
                )
                .map_err(err("vkBeginCommandBuffer"))?;
            device.cmd_bind_pipeline(cb, vk::PipelineBindPoint::COMPUTE, kernel.pipeline);
            device.cmd_bind_descriptor_sets(
                cb,
                vk::PipelineBindPoint::COMPUTE,
                self.table.layout,
                0,
                &[self.table.set],
                &[],
            );
            device.cmd_push_constants(
                cb,
                self.table.layout,
                vk::ShaderStageFlags::COMPUTE,
                0,
                &[0; PUSH_BYTES as usize],
            );
            device.cmd_dispatch(cb, 0, 1, 1);
            device
                .end_command_buffer(cb)
                .map_err(err("vkEndCommandBuffer"))?;
            let cbs = [vk::CommandBufferSubmitInfo::default().command_buffer(cb)];
            let submit = [vk::SubmitInfo2::default().command_buffer_infos(&cbs)];
            device
                .queue_submit2(gpu.queue, &submit, vk::Fence::null())
                .map_err(err("vkQueueSubmit2"))?;
        }
        Ok(())
    }

    /// Waits for every warm-up dispatch (a fence signals after all earlier submissions).
    pub fn wait(self) -> Result<()> {
        let waited = if self.command_buffers.is_empty() {
            Ok(())
        } else {
            self.gpu.run_once("compiling the kernels", |_| {})
        };
        for cb in self.command_buffers {
            self.gpu.free_command_buffer(cb);
        }
        waited
    }
}
