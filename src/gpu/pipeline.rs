//! Compute pipelines that share one descriptor set (every binding of a schedule) and one
//! 16-byte push-constant block; the WGSL declarations of the bindings are generated here, so the
//! binding numbers have one definition.

use super::shader::{self, Target};
use super::{vk_err, Buffer, Gpu};
use crate::{Error, Result};
use ash::vk;
use std::ffi::CString;

/// Bytes of push constants every kernel gets (`Push` in shaders/shared/types.wgsl).
pub const PUSH_BYTES: u32 = 16;

/// lavapipe's maxPerStageDescriptorStorageBuffers; the schedule stays within it (and the
/// device's own limit is checked too).
pub const MAX_BINDINGS: usize = 32;

#[derive(Clone, Copy, Debug)]
pub struct Binding {
    pub name: &'static str,
    /// The WGSL type of the binding, e.g. `array<vec4<f32>>`.
    pub ty: &'static str,
    pub read_only: bool,
}

/// The bindings of a schedule, numbered in order, and the descriptor set that holds them.
pub struct BindingTable {
    pub bindings: Vec<Binding>,
    device: ash::Device,
    set_layout: vk::DescriptorSetLayout,
    pool: vk::DescriptorPool,
    pub set: vk::DescriptorSet,
    pub layout: vk::PipelineLayout,
}

impl BindingTable {
    pub fn new(gpu: &Gpu, bindings: Vec<Binding>) -> Result<BindingTable> {
        let device_limit = gpu.limits.max_per_stage_descriptor_storage_buffers as usize;
        if bindings.len() > MAX_BINDINGS.min(device_limit) {
            return Err(Error::Vulkan(format!(
                "{} storage buffers in one stage; the device allows {device_limit} (kept at most {MAX_BINDINGS})",
                bindings.len()
            )));
        }
        let device = &gpu.device;
        let layout_bindings: Vec<_> = (0..bindings.len() as u32)
            .map(|i| {
                vk::DescriptorSetLayoutBinding::default()
                    .binding(i)
                    .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                    .descriptor_count(1)
                    .stage_flags(vk::ShaderStageFlags::COMPUTE)
            })
            .collect();
        let set_layout = unsafe {
            device.create_descriptor_set_layout(
                &vk::DescriptorSetLayoutCreateInfo::default().bindings(&layout_bindings),
                None,
            )
        }
        .map_err(vk_err("vkCreateDescriptorSetLayout"))?;
        let sizes = [vk::DescriptorPoolSize {
            ty: vk::DescriptorType::STORAGE_BUFFER,
            descriptor_count: bindings.len().max(1) as u32,
        }];
        let pool = unsafe {
            device.create_descriptor_pool(
                &vk::DescriptorPoolCreateInfo::default()
                    .max_sets(1)
                    .pool_sizes(&sizes),
                None,
            )
        }
        .map_err(vk_err("vkCreateDescriptorPool"))?;
        let layouts = [set_layout];
        let set = unsafe {
            device.allocate_descriptor_sets(
                &vk::DescriptorSetAllocateInfo::default()
                    .descriptor_pool(pool)
                    .set_layouts(&layouts),
            )
        }
        .map_err(vk_err("vkAllocateDescriptorSets"))?[0];
        let push = [vk::PushConstantRange::default()
            .stage_flags(vk::ShaderStageFlags::COMPUTE)
            .size(PUSH_BYTES)];
        let layout = unsafe {
            device.create_pipeline_layout(
                &vk::PipelineLayoutCreateInfo::default()
                    .set_layouts(&layouts)
                    .push_constant_ranges(&push),
                None,
            )
        }
        .map_err(vk_err("vkCreatePipelineLayout"))?;
        Ok(BindingTable {
            bindings,
            device: device.clone(),
            set_layout,
            pool,
            set,
            layout,
        })
    }

    /// Points every binding at its buffer (`buffers` in binding order).
    pub fn bind(&self, buffers: &[&Buffer]) {
        assert_eq!(buffers.len(), self.bindings.len(), "one buffer per binding");
        let infos: Vec<[vk::DescriptorBufferInfo; 1]> = buffers
            .iter()
            .map(|b| {
                [vk::DescriptorBufferInfo::default()
                    .buffer(b.raw)
                    .range(vk::WHOLE_SIZE)]
            })
            .collect();
        let writes: Vec<_> = infos
            .iter()
            .enumerate()
            .map(|(i, info)| {
                vk::WriteDescriptorSet::default()
                    .dst_set(self.set)
                    .dst_binding(i as u32)
                    .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                    .buffer_info(info)
            })
            .collect();
        unsafe { self.device.update_descriptor_sets(&writes, &[]) };
    }
}

/// WGSL for `bindings` numbered in order, and the push constants.
pub fn declarations(bindings: &[Binding]) -> String {
    let mut s = String::from("// Generated from the Rust binding table (src/gpu/pipeline.rs).\n");
    for (i, b) in bindings.iter().enumerate() {
        let access = if b.read_only { "read" } else { "read_write" };
        s.push_str(&format!(
            "@group(0) @binding({i}) var<storage, {access}> {}: {};\n",
            b.name, b.ty
        ));
    }
    s.push_str("var<immediate> push: Push;\n");
    s
}

impl Drop for BindingTable {
    fn drop(&mut self) {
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
    pub name: &'static str,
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
        let target = Target {
            int64_atomics: gpu.int64_atomics,
            zero_init_workgroup_memory: gpu.zero_init_workgroup_memory,
        };
        let src = shader::compose(name, prelude)?;
        let spv = shader::compile(name, &src, target, overrides)?;
        let device = &gpu.device;
        let module = unsafe {
            device.create_shader_module(&vk::ShaderModuleCreateInfo::default().code(&spv), None)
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
        let result =
            unsafe { device.create_compute_pipelines(vk::PipelineCache::null(), &info, None) };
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
        unsafe { self.device.destroy_pipeline(self.pipeline, None) };
    }
}
