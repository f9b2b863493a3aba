//! Acceleration structures that the device builds from the scene's triangles, for ray queries
//! (`--traversal ray-query`): one bottom level under a top level of one instance. The opaque
//! triangles are one geometry, flagged opaque so that the device never hands the shader their
//! candidates; the alpha-tested ones a second, whose candidates the shader accepts or lets pass.

use super::{vk_err, Buffer, Gpu};
use crate::{Error, Result};
use ash::khr::acceleration_structure;
use ash::vk;

/// A built top-level acceleration structure and what it is made of.
pub struct SceneAccel {
    /// The top level, which the shaders' ray queries trace (over one instance of the bottom
    /// level).
    pub top: vk::AccelerationStructureKHR,
    bottom: vk::AccelerationStructureKHR,
    // The structures' memory, released after them (`Drop`).
    _storage: Vec<Buffer>,
    loader: acceleration_structure::Device,
}

/// One level's structure, its memory, and the scratch memory of its build.
struct Level {
    handle: vk::AccelerationStructureKHR,
    storage: Buffer,
    scratch: Buffer,
}

impl SceneAccel {
    /// Builds the structures over `positions`: `opaque` triangles first, then the alpha-tested
    /// `alpha` ones (each by its three vertex indices). A hit's primitive index counts within
    /// its geometry: geometry 0 holds the opaque triangles, geometry 1 the others.
    pub fn build(
        gpu: &Gpu,
        positions: &[[f32; 3]],
        opaque: &[[u32; 3]],
        alpha: &[[u32; 3]],
    ) -> Result<SceneAccel> {
        let Some(loader) = gpu.accel.clone() else {
            return Err(Error::Vulkan(format!(
                "device {} has no ray queries (VK_KHR_ray_query and VK_KHR_acceleration_structure); use --traversal bvh",
                gpu.info.name
            )));
        };
        let input = vk::BufferUsageFlags::ACCELERATION_STRUCTURE_BUILD_INPUT_READ_ONLY_KHR;
        let vertices = Buffer::upload_addressed(gpu, "ray-query vertices", positions, input)?;
        let indices: Vec<[u32; 3]> = opaque.iter().chain(alpha).copied().collect();
        let index_buffer = Buffer::upload_addressed(gpu, "ray-query indices", &indices, input)?;

        let triangles = vk::AccelerationStructureGeometryTrianglesDataKHR::default()
            .vertex_format(vk::Format::R32G32B32_SFLOAT)
            .vertex_data(vk::DeviceOrHostAddressConstKHR {
                device_address: vertices.device_address(),
            })
            .vertex_stride(12)
            .max_vertex(positions.len().saturating_sub(1) as u32)
            .index_type(vk::IndexType::UINT32)
            .index_data(vk::DeviceOrHostAddressConstKHR {
                device_address: index_buffer.device_address(),
            });
        let geometry = |flags| {
            vk::AccelerationStructureGeometryKHR::default()
                .geometry_type(vk::GeometryTypeKHR::TRIANGLES)
                .geometry(vk::AccelerationStructureGeometryDataKHR { triangles })
                .flags(flags)
        };
        let mut geometries = vec![geometry(vk::GeometryFlagsKHR::OPAQUE)];
        let mut ranges = vec![vk::AccelerationStructureBuildRangeInfoKHR::default()
            .primitive_count(opaque.len() as u32)];
        if !alpha.is_empty() {
            geometries.push(geometry(
                vk::GeometryFlagsKHR::NO_DUPLICATE_ANY_HIT_INVOCATION,
            ));
            ranges.push(
                vk::AccelerationStructureBuildRangeInfoKHR::default()
                    .primitive_count(alpha.len() as u32)
                    .primitive_offset((opaque.len() * 12) as u32),
            );
        }
        let bottom = Level::new(
            gpu,
            &loader,
            "bottom-level acceleration structure",
            vk::AccelerationStructureTypeKHR::BOTTOM_LEVEL,
            &geometries,
            &ranges,
        )?;

        let address = unsafe {
            loader.get_acceleration_structure_device_address(
                &vk::AccelerationStructureDeviceAddressInfoKHR::default()
                    .acceleration_structure(bottom.handle),
            )
        };
        let instance = vk::AccelerationStructureInstanceKHR {
            transform: vk::TransformMatrixKHR {
                matrix: [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0],
            },
            instance_custom_index_and_mask: vk::Packed24_8::new(0, 0xff),
            instance_shader_binding_table_record_offset_and_flags: vk::Packed24_8::new(
                0,
                vk::GeometryInstanceFlagsKHR::TRIANGLE_FACING_CULL_DISABLE.as_raw() as u8,
            ),
            acceleration_structure_reference: vk::AccelerationStructureReferenceKHR {
                device_handle: address,
            },
        };
        // The instance record as bytes (ash's struct is not Pod: it holds a union).
        let record: [u8; std::mem::size_of::<vk::AccelerationStructureInstanceKHR>()] =
            unsafe { std::mem::transmute(instance) };
        let instances = Buffer::upload_addressed(gpu, "ray-query instance", &record, input)?;
        let top_geometry = [vk::AccelerationStructureGeometryKHR::default()
            .geometry_type(vk::GeometryTypeKHR::INSTANCES)
            .geometry(vk::AccelerationStructureGeometryDataKHR {
                instances: vk::AccelerationStructureGeometryInstancesDataKHR::default().data(
                    vk::DeviceOrHostAddressConstKHR {
                        device_address: instances.device_address(),
                    },
                ),
            })
            .flags(vk::GeometryFlagsKHR::OPAQUE)];
        let top_range = [vk::AccelerationStructureBuildRangeInfoKHR::default().primitive_count(1)];
        let top = match Level::new(
            gpu,
            &loader,
            "top-level acceleration structure",
            vk::AccelerationStructureTypeKHR::TOP_LEVEL,
            &top_geometry,
            &top_range,
        ) {
            Ok(t) => t,
            Err(e) => {
                unsafe { loader.destroy_acceleration_structure(bottom.handle, None) };
                return Err(e);
            }
        };
        drop((bottom.scratch, top.scratch));
        Ok(SceneAccel {
            top: top.handle,
            bottom: bottom.handle,
            _storage: vec![bottom.storage, top.storage],
            loader,
        })
    }
}

impl Level {
    /// Creates a structure of `ty` over `geometries` and builds it, waiting for the build.
    fn new(
        gpu: &Gpu,
        loader: &acceleration_structure::Device,
        name: &str,
        ty: vk::AccelerationStructureTypeKHR,
        geometries: &[vk::AccelerationStructureGeometryKHR],
        ranges: &[vk::AccelerationStructureBuildRangeInfoKHR],
    ) -> Result<Level> {
        let mut info = vk::AccelerationStructureBuildGeometryInfoKHR::default()
            .ty(ty)
            .flags(vk::BuildAccelerationStructureFlagsKHR::PREFER_FAST_TRACE)
            .mode(vk::BuildAccelerationStructureModeKHR::BUILD)
            .geometries(geometries);
        let counts: Vec<u32> = ranges.iter().map(|r| r.primitive_count).collect();
        let mut sizes = vk::AccelerationStructureBuildSizesInfoKHR::default();
        unsafe {
            loader.get_acceleration_structure_build_sizes(
                vk::AccelerationStructureBuildTypeKHR::DEVICE,
                &info,
                &counts,
                &mut sizes,
            )
        };
        let storage = Buffer::addressed(
            gpu,
            name,
            sizes.acceleration_structure_size,
            false,
            vk::BufferUsageFlags::ACCELERATION_STRUCTURE_STORAGE_KHR,
        )?;
        let mut props = vk::PhysicalDeviceAccelerationStructurePropertiesKHR::default();
        let mut props2 = vk::PhysicalDeviceProperties2::default().push_next(&mut props);
        unsafe {
            gpu.instance
                .get_physical_device_properties2(gpu.physical, &mut props2)
        };
        let align = u64::from(props.min_acceleration_structure_scratch_offset_alignment).max(1);
        let scratch = Buffer::addressed(
            gpu,
            &format!("{name} (scratch)"),
            sizes.build_scratch_size + align,
            false,
            vk::BufferUsageFlags::empty(),
        )?;
        let handle = unsafe {
            loader.create_acceleration_structure(
                &vk::AccelerationStructureCreateInfoKHR::default()
                    .buffer(storage.raw)
                    .size(sizes.acceleration_structure_size)
                    .ty(ty),
                None,
            )
        }
        .map_err(|r| vk_err(&format!("vkCreateAccelerationStructureKHR ({name})"))(r))?;
        info = info
            .dst_acceleration_structure(handle)
            .scratch_data(vk::DeviceOrHostAddressKHR {
                device_address: scratch.device_address().next_multiple_of(align),
            });
        let built = gpu.run_once(&format!("the build of the {name}"), |cb| unsafe {
            loader.cmd_build_acceleration_structures(cb, &[info], &[ranges]);
            let barrier = [vk::MemoryBarrier2::default()
                .src_stage_mask(vk::PipelineStageFlags2::ACCELERATION_STRUCTURE_BUILD_KHR)
                .src_access_mask(vk::AccessFlags2::ACCELERATION_STRUCTURE_WRITE_KHR)
                .dst_stage_mask(
                    vk::PipelineStageFlags2::ACCELERATION_STRUCTURE_BUILD_KHR
                        | vk::PipelineStageFlags2::COMPUTE_SHADER,
                )
                .dst_access_mask(vk::AccessFlags2::ACCELERATION_STRUCTURE_READ_KHR)];
            gpu.device.cmd_pipeline_barrier2(
                cb,
                &vk::DependencyInfo::default().memory_barriers(&barrier),
            );
        });
        if let Err(e) = built {
            unsafe { loader.destroy_acceleration_structure(handle, None) };
            return Err(e);
        }
        Ok(Level {
            handle,
            storage,
            scratch,
        })
    }
}

impl Drop for SceneAccel {
    fn drop(&mut self) {
        unsafe {
            self.loader.destroy_acceleration_structure(self.top, None);
            self.loader
                .destroy_acceleration_structure(self.bottom, None);
        }
    }
}
