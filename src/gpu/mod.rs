//! A thin ash layer: headless instance and device, buffers, compute pipelines from WGSL (naga),
//! timestamp queries. Every failure is an `Error::Vulkan` that says which call failed. What a
//! driver needs done differently is its `driver::Profile`'s to say.

pub mod accel;
pub mod buffer;
pub mod compile;
pub mod device_info;
pub mod driver;
mod fold;
mod guard;
pub mod pipeline;
pub mod pipeline_cache;
pub mod shader;
pub mod table;
pub mod timing;

pub use buffer::Buffer;
pub use device_info::{DeviceInfo, DeviceKind};
pub use driver::{Driver, Profile};
pub use pipeline::{BindingTable, Kernel, Resource, WarmUp};
pub use table::Table;

use crate::{Error, Result};
use ash::vk;
use guard::Guard;
use std::ffi::c_void;
use std::sync::atomic::{AtomicU32, Ordering};

/// Validation messages of severity error seen since start (when `PATHWAVE_VALIDATION=1`).
static VALIDATION_ERRORS: AtomicU32 = AtomicU32::new(0);

/// Validation messages of severity error seen since start (0 unless `PATHWAVE_VALIDATION=1`).
pub fn validation_errors() -> u32 {
    VALIDATION_ERRORS.load(Ordering::Relaxed)
}

/// The validation layer's messages, counted and printed.
///
/// # Safety
///
/// The loader calls it with `data` null or pointing at callback data valid for the call.
unsafe extern "system" fn debug_callback(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    _types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    _user: *mut c_void,
) -> vk::Bool32 {
    // SAFETY: `data` is null or valid for this call (the function's contract), and its message
    // a NUL-terminated string that the copy below outlives no longer than the call.
    let msg = unsafe { data.as_ref().and_then(|d| d.message_as_c_str()) }
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::ERROR) {
        VALIDATION_ERRORS.fetch_add(1, Ordering::Relaxed);
        eprintln!("vulkan validation error: {msg}");
    } else {
        eprintln!("vulkan validation warning: {msg}");
    }
    vk::FALSE
}

/// `Error::Vulkan` naming the call that failed.
pub(crate) fn vk_err(call: &str) -> impl Fn(vk::Result) -> Error + '_ {
    move |r| {
        let hint = match r {
            vk::Result::ERROR_DEVICE_LOST => " (the device was lost: a driver reset or a fault)",
            vk::Result::ERROR_OUT_OF_DEVICE_MEMORY | vk::Result::ERROR_OUT_OF_HOST_MEMORY => {
                " (out of memory: the scene's tables and the path state must fit; a smaller --wavefront-size shrinks the path state)"
            }
            _ => "",
        };
        Error::Vulkan(format!("{call} failed: {r:?}{hint}"))
    }
}

fn version_string(v: u32) -> String {
    format!(
        "{}.{}.{}",
        vk::api_version_major(v),
        vk::api_version_minor(v),
        vk::api_version_patch(v)
    )
}

/// How long a submission may take unless its caller knows better (`submit_and_wait_within`).
pub const DEFAULT_FENCE_TIMEOUT: std::time::Duration = std::time::Duration::from_secs(600);

/// The validation layer's debug messenger and the functions that destroy it.
type Messenger = (ash::ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT);

/// The device and the queue the wavefront runs on.
///
/// Threads: pipelines may be made on several at once (the driver synchronises the pipeline
/// cache), but command buffers are allocated, recorded, submitted and freed on one thread at a
/// time, as Vulkan requires of the pool and the queue (the wavefront does all of that on its
/// own thread).
pub struct Gpu {
    _entry: ash::Entry,
    /// The Vulkan instance.
    pub instance: ash::Instance,
    debug: Option<Messenger>,
    /// The physical device chosen.
    pub physical: vk::PhysicalDevice,
    /// The logical device made on it.
    pub device: ash::Device,
    /// The compute queue every submission goes to.
    pub queue: vk::Queue,
    /// The queue's family index.
    pub queue_family: u32,
    /// What `pathwave devices` says about the device.
    pub info: DeviceInfo,
    /// The device's limits.
    pub limits: vk::PhysicalDeviceLimits,
    /// The device's memory types and heaps.
    pub memory: vk::PhysicalDeviceMemoryProperties,
    /// Nanoseconds per timestamp tick.
    pub timestamp_period: f64,
    /// The mask of the valid bits of the queue's timestamps.
    pub timestamp_mask: u64,
    /// `shaderZeroInitializeWorkgroupMemory` is enabled: shaders may zero-initialise their
    /// workgroup memory.
    pub zero_init_workgroup_memory: bool,
    /// 64-bit integer atomics on storage buffers are enabled.
    pub int64_atomics: bool,
    /// The acceleration-structure functions, where the device has ray queries.
    pub accel: Option<ash::khr::acceleration_structure::Device>,
    command_pool: vk::CommandPool,
    fence: vk::Fence,
    /// Every pipeline is created through it; `save_pipeline_cache` writes it to disk.
    pub pipeline_cache: vk::PipelineCache,
    cache: std::sync::Mutex<pipeline_cache::PipelineCache>,
    warnings: std::sync::Mutex<Vec<String>>,
    /// Set when a submission timed out or the device was lost: the device may still run that
    /// work, so from then on nothing it might use is freed or waited for (see `Buffer`'s drop).
    faulted: std::sync::Arc<std::sync::atomic::AtomicBool>,
}

/// What `Gpu::with_validation` makes after the instance.
struct DeviceParts {
    physical: vk::PhysicalDevice,
    device: ash::Device,
    queue: vk::Queue,
    queue_family: u32,
    info: DeviceInfo,
    limits: vk::PhysicalDeviceLimits,
    memory: vk::PhysicalDeviceMemoryProperties,
    timestamp_period: f64,
    timestamp_mask: u64,
    features: Features,
    command_pool: vk::CommandPool,
    fence: vk::Fence,
    cache: pipeline_cache::PipelineCache,
    warnings: Vec<String>,
}

/// The features pathwave enables where the device has them.
#[derive(Clone, Copy)]
struct Features {
    int64: bool,
    int64_atomics: bool,
    zero_init: bool,
    ray_query: bool,
}

fn load_entry() -> Result<ash::Entry> {
    // SAFETY: loading the Vulkan loader runs its initialisers, which make no demands on us;
    // the entry keeps the library loaded while any instance made through it lives (`Gpu`
    // holds it, and drops it last).
    unsafe { ash::Entry::load() }.map_err(|e| {
        Error::Vulkan(format!(
            "cannot load the Vulkan loader (libvulkan.so.1): {e}; on Debian: apt-get install libvulkan1 mesa-vulkan-drivers"
        ))
    })
}

/// What the debug messenger hears: errors and warnings of every type, to `debug_callback`.
fn messenger_info() -> vk::DebugUtilsMessengerCreateInfoEXT<'static> {
    vk::DebugUtilsMessengerCreateInfoEXT::default()
        .message_severity(
            vk::DebugUtilsMessageSeverityFlagsEXT::ERROR
                | vk::DebugUtilsMessageSeverityFlagsEXT::WARNING,
        )
        .message_type(
            vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
                | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
        )
        .pfn_user_callback(Some(debug_callback))
}

/// A Vulkan 1.3 instance, with the validation layer where `validation` (the layer must be
/// installed); destroyed on drop unless kept. `entry` must outlive it.
fn create_instance(
    entry: &ash::Entry,
    validation: bool,
) -> Result<Guard<ash::Instance, impl FnOnce(&ash::Instance)>> {
    // SAFETY: a global command of a loaded loader, with no arguments to get wrong.
    let version = unsafe { entry.try_enumerate_instance_version() }
        .map_err(vk_err("vkEnumerateInstanceVersion"))?
        .unwrap_or(vk::API_VERSION_1_0);
    if version < vk::API_VERSION_1_3 {
        return Err(Error::Vulkan(format!(
            "the Vulkan loader supports version {}; pathwave needs 1.3",
            version_string(version)
        )));
    }
    let layer = c"VK_LAYER_KHRONOS_validation";
    let mut layers = Vec::new();
    let mut extensions = Vec::new();
    if validation {
        // SAFETY: a global command of a loaded loader.
        let available = unsafe { entry.enumerate_instance_layer_properties() }
            .map_err(vk_err("vkEnumerateInstanceLayerProperties"))?;
        if !available
            .iter()
            .any(|l| l.layer_name_as_c_str() == Ok(layer))
        {
            return Err(Error::Vulkan(
                "PATHWAVE_VALIDATION=1 but VK_LAYER_KHRONOS_validation is not installed (Debian: vulkan-validationlayers)".into(),
            ));
        }
        layers.push(layer.as_ptr());
        extensions.push(ash::ext::debug_utils::NAME.as_ptr());
    }
    let app = vk::ApplicationInfo::default()
        .application_name(c"pathwave")
        .engine_name(c"pathwave")
        .api_version(vk::API_VERSION_1_3);
    // Validation of the instance's own creation and destruction goes through this one.
    let mut during_create = messenger_info();
    let mut info = vk::InstanceCreateInfo::default()
        .application_info(&app)
        .enabled_layer_names(&layers)
        .enabled_extension_names(&extensions);
    if validation {
        info = info.push_next(&mut during_create);
    }
    // SAFETY: the create info and everything it points at (names from 'static C strings, the
    // application info, the chained messenger info) outlive the call; the layer and its
    // extension were checked above.
    let instance =
        unsafe { entry.create_instance(&info, None) }.map_err(vk_err("vkCreateInstance"))?;
    Ok(Guard::new(instance, |instance: &ash::Instance| {
        // SAFETY: every object made from the instance is gone by now: a guard is kept (and
        // then `Gpu`'s drop destroys it last) or drops after the guards of what came later.
        unsafe { instance.destroy_instance(None) }
    }))
}

/// The validation layer's messenger on `instance` (made with the layer and debug utils
/// enabled); destroyed on drop unless kept.
fn create_messenger(
    entry: &ash::Entry,
    instance: &ash::Instance,
) -> Result<Guard<Messenger, impl FnOnce(&Messenger)>> {
    let loader = ash::ext::debug_utils::Instance::new(entry, instance);
    // SAFETY: `instance` has VK_EXT_debug_utils enabled (with validation); the info is 'static.
    let messenger = unsafe { loader.create_debug_utils_messenger(&messenger_info(), None) }
        .map_err(vk_err("vkCreateDebugUtilsMessengerEXT"))?;
    Ok(Guard::new(
        (loader, messenger),
        |(loader, messenger): &Messenger| {
            // SAFETY: the messenger was made by this loader, and its guard drops before the
            // instance's (or `Gpu`'s drop destroys it before the instance).
            unsafe { loader.destroy_debug_utils_messenger(*messenger, None) }
        },
    ))
}

/// Every Vulkan device with what matters for the wavefront.
pub fn list_devices() -> Result<Vec<DeviceInfo>> {
    let entry = load_entry()?;
    let instance = create_instance(&entry, false)?;
    // SAFETY: `instance` is live until its guard drops at the end of this function.
    let devices = unsafe { instance.enumerate_physical_devices() }
        .map_err(vk_err("vkEnumeratePhysicalDevices"))?;
    Ok(devices
        .iter()
        .enumerate()
        .map(|(i, &pd)| device_info::describe(&instance, i, pd))
        .collect())
}

/// The physical device `selector` names (an index or a name substring) or, with none, the
/// most preferred (`DeviceKind::preference`), with what it is.
fn choose_device(
    instance: &ash::Instance,
    selector: Option<&str>,
) -> Result<(vk::PhysicalDevice, DeviceInfo)> {
    // SAFETY: `instance` is live (the caller holds it).
    let physicals = unsafe { instance.enumerate_physical_devices() }
        .map_err(vk_err("vkEnumeratePhysicalDevices"))?;
    let infos: Vec<DeviceInfo> = physicals
        .iter()
        .enumerate()
        .map(|(i, &pd)| device_info::describe(instance, i, pd))
        .collect();
    let chosen = match selector {
        Some(s) => match s.parse::<usize>() {
            Ok(i) => infos.get(i),
            Err(_) => infos
                .iter()
                .find(|d| d.name.to_lowercase().contains(&s.to_lowercase())),
        }
        .ok_or_else(|| {
            Error::Vulkan(format!(
                "no Vulkan device matches '{s}' (devices: {})",
                infos
                    .iter()
                    .map(|d| format!("{}: {}", d.index, d.name))
                    .collect::<Vec<_>>()
                    .join(", ")
            ))
        })?,
        None => infos
            .iter()
            .min_by_key(|d| (d.kind.preference(), d.index))
            .ok_or_else(|| {
                Error::Vulkan(
                    "no Vulkan device found; on Debian, lavapipe is apt-get install mesa-vulkan-drivers".into(),
                )
            })?,
    };
    Ok((physicals[chosen.index], chosen.clone()))
}

/// The first queue family of `physical` with compute, and its timestamps' valid bits.
fn compute_queue(
    instance: &ash::Instance,
    physical: vk::PhysicalDevice,
    name: &str,
) -> Result<(u32, u32)> {
    // SAFETY: `physical` is one of `instance`'s devices.
    let families = unsafe { instance.get_physical_device_queue_family_properties(physical) };
    let family = families
        .iter()
        .position(|f| f.queue_flags.contains(vk::QueueFlags::COMPUTE))
        .ok_or_else(|| Error::Vulkan(format!("device {name} has no compute queue")))?;
    Ok((family as u32, families[family].timestamp_valid_bits))
}

impl Features {
    /// What `physical` has of the features pathwave uses; an error where it lacks one it
    /// needs (synchronization2).
    fn of(
        instance: &ash::Instance,
        physical: vk::PhysicalDevice,
        info: &DeviceInfo,
    ) -> Result<Features> {
        let mut f12 = vk::PhysicalDeviceVulkan12Features::default();
        let mut f13 = vk::PhysicalDeviceVulkan13Features::default();
        let mut f2 = vk::PhysicalDeviceFeatures2::default()
            .push_next(&mut f12)
            .push_next(&mut f13);
        // SAFETY: `physical` is one of `instance`'s devices, a Vulkan 1.3 one (checked before),
        // so it knows both chained structs; they outlive the call.
        unsafe { instance.get_physical_device_features2(physical, &mut f2) };
        let int64 = f2.features.shader_int64 == vk::TRUE;
        if f13.synchronization2 != vk::TRUE {
            return Err(Error::Vulkan(format!(
                "device {} lacks the Vulkan 1.3 feature synchronization2",
                info.name
            )));
        }
        Ok(Features {
            int64,
            int64_atomics: int64 && f12.shader_buffer_int64_atomics == vk::TRUE,
            zero_init: f13.shader_zero_initialize_workgroup_memory == vk::TRUE,
            ray_query: info.ray_query,
        })
    }
}

/// A logical device on `physical` with one queue of `queue_family` and `features` enabled (the
/// ray-query features and extensions only where the device has them all).
fn create_device(
    instance: &ash::Instance,
    physical: vk::PhysicalDevice,
    queue_family: u32,
    features: Features,
) -> Result<ash::Device> {
    let mut en12 = vk::PhysicalDeviceVulkan12Features::default()
        .shader_buffer_int64_atomics(features.int64_atomics)
        .buffer_device_address(features.ray_query);
    let mut en13 = vk::PhysicalDeviceVulkan13Features::default()
        .synchronization2(true)
        .shader_zero_initialize_workgroup_memory(features.zero_init);
    let mut en_accel =
        vk::PhysicalDeviceAccelerationStructureFeaturesKHR::default().acceleration_structure(true);
    let mut en_query = vk::PhysicalDeviceRayQueryFeaturesKHR::default().ray_query(true);
    let mut en2 = vk::PhysicalDeviceFeatures2::default()
        .features(vk::PhysicalDeviceFeatures::default().shader_int64(features.int64))
        .push_next(&mut en12)
        .push_next(&mut en13);
    let device_extensions: Vec<*const std::ffi::c_char> = if features.ray_query {
        en2 = en2.push_next(&mut en_accel).push_next(&mut en_query);
        device_info::RAY_QUERY_EXTENSIONS
            .iter()
            .map(|n| n.as_ptr())
            .collect()
    } else {
        Vec::new()
    };
    let priorities = [1.0f32];
    let queues = [vk::DeviceQueueCreateInfo::default()
        .queue_family_index(queue_family)
        .queue_priorities(&priorities)];
    let info = vk::DeviceCreateInfo::default()
        .queue_create_infos(&queues)
        .enabled_extension_names(&device_extensions)
        .push_next(&mut en2);
    // SAFETY: `physical` is one of `instance`'s devices and has every feature and extension
    // asked for (`Features::of`, `describe`); the create info and all it points at outlive the
    // call.
    unsafe { instance.create_device(physical, &info, None) }.map_err(vk_err("vkCreateDevice"))
}

/// The mask of a timestamp's `valid_bits` low bits.
fn timestamp_mask(valid_bits: u32) -> u64 {
    if valid_bits >= 64 {
        u64::MAX
    } else {
        (1u64 << valid_bits) - 1
    }
}

impl DeviceParts {
    /// Opens `physical` (which `info` describes): its device, queue, command pool, fence and
    /// pipeline cache. On an error, what was made is destroyed (by its guard).
    fn open(
        instance: &ash::Instance,
        physical: vk::PhysicalDevice,
        info: DeviceInfo,
    ) -> Result<DeviceParts> {
        // SAFETY: `physical` is one of `instance`'s devices.
        let props = unsafe { instance.get_physical_device_properties(physical) };
        if props.api_version < vk::API_VERSION_1_3 {
            return Err(Error::Vulkan(format!(
                "device {} supports Vulkan {}; pathwave needs 1.3",
                info.name, info.api_version
            )));
        }
        let (queue_family, valid_bits) = compute_queue(instance, physical, &info.name)?;
        let features = Features::of(instance, physical, &info)?;
        let device = Guard::new(
            create_device(instance, physical, queue_family, features)?,
            |device: &ash::Device| {
                // SAFETY: the guards of the device's objects drop before this one (or are
                // kept, and `Gpu`'s drop destroys them first); no work was submitted.
                unsafe { device.destroy_device(None) }
            },
        );
        // SAFETY: the device was made with one queue of this family.
        let queue = unsafe { device.get_device_queue(queue_family, 0) };
        let pool_info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(queue_family)
            .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER);
        // SAFETY: the device is live, and the family is one it has a queue of.
        let pool = unsafe { device.create_command_pool(&pool_info, None) }
            .map_err(vk_err("vkCreateCommandPool"))?;
        // SAFETY: the pool is the device's, and no command buffer of it was submitted.
        let pool = Guard::new(pool, |&pool| unsafe {
            device.destroy_command_pool(pool, None)
        });
        // SAFETY: the device is live.
        let fence = unsafe { device.create_fence(&vk::FenceCreateInfo::default(), None) }
            .map_err(vk_err("vkCreateFence"))?;
        // SAFETY: the fence is the device's, and no submission signals it.
        let fence = Guard::new(fence, |&fence| unsafe { device.destroy_fence(fence, None) });
        let mut warnings = Vec::new();
        let dir = pipeline_cache::default_dir();
        let key = pipeline_cache::CacheKey::of(&props);
        let cache = pipeline_cache::PipelineCache::open(&device, &key, dir.as_deref(), &mut |w| {
            warnings.push(w)
        })?;
        // SAFETY: `physical` is one of `instance`'s devices.
        let memory = unsafe { instance.get_physical_device_memory_properties(physical) };
        // Nothing fails from here: the guards hand their objects on, the device's last.
        let (command_pool, fence) = (pool.keep(), fence.keep());
        Ok(DeviceParts {
            physical,
            device: device.keep(),
            queue,
            queue_family,
            info,
            limits: props.limits,
            memory,
            timestamp_period: props.limits.timestamp_period as f64,
            timestamp_mask: timestamp_mask(valid_bits),
            features,
            command_pool,
            fence,
            cache,
            warnings,
        })
    }
}

impl Gpu {
    /// Opens a device: `selector` is an index or a name substring; otherwise discrete GPU first,
    /// then integrated, then CPU (lavapipe). Validation when `PATHWAVE_VALIDATION=1`.
    pub fn new(selector: Option<&str>) -> Result<Gpu> {
        let validation = std::env::var("PATHWAVE_VALIDATION").is_ok_and(|v| v == "1");
        Gpu::with_validation(selector, validation)
    }

    /// Whether `VK_LAYER_KHRONOS_validation` is installed.
    pub fn validation_available() -> bool {
        let Ok(entry) = load_entry() else {
            return false;
        };
        // SAFETY: a global command of a loaded loader.
        unsafe { entry.enumerate_instance_layer_properties() }.is_ok_and(|layers| {
            layers
                .iter()
                .any(|l| l.layer_name_as_c_str() == Ok(c"VK_LAYER_KHRONOS_validation"))
        })
    }

    /// As `new`, with validation (which then fails on a missing layer) chosen by the caller.
    pub fn with_validation(selector: Option<&str>, validation: bool) -> Result<Gpu> {
        let entry = load_entry()?;
        // On an error, the guards destroy the messenger and then the instance, while the
        // loader is still loaded.
        let instance = create_instance(&entry, validation)?;
        let debug = match validation {
            true => Some(create_messenger(&entry, &instance)?),
            false => None,
        };
        let (physical, info) = choose_device(&instance, selector)?;
        let parts = DeviceParts::open(&instance, physical, info)?;
        let accel = parts
            .info
            .ray_query
            .then(|| ash::khr::acceleration_structure::Device::new(&instance, &parts.device));
        let debug = debug.map(Guard::keep);
        Ok(Gpu {
            _entry: entry,
            accel,
            instance: instance.keep(),
            debug,
            physical: parts.physical,
            device: parts.device,
            queue: parts.queue,
            queue_family: parts.queue_family,
            info: parts.info,
            limits: parts.limits,
            memory: parts.memory,
            timestamp_period: parts.timestamp_period,
            timestamp_mask: parts.timestamp_mask,
            zero_init_workgroup_memory: parts.features.zero_init,
            int64_atomics: parts.features.int64_atomics,
            command_pool: parts.command_pool,
            fence: parts.fence,
            pipeline_cache: parts.cache.raw,
            cache: std::sync::Mutex::new(parts.cache),
            warnings: std::sync::Mutex::new(parts.warnings),
            faulted: Default::default(),
        })
    }

    /// Whether a submission timed out or lost the device (`Error::DeviceFault`): the device is
    /// then never waited for or torn down again, and every later submission fails at once.
    pub fn faulted(&self) -> bool {
        self.faulted.load(std::sync::atomic::Ordering::SeqCst)
    }

    /// The flag `faulted` reads, for the objects made on the device to check as they drop.
    pub(crate) fn fault_flag(&self) -> std::sync::Arc<std::sync::atomic::AtomicBool> {
        self.faulted.clone()
    }

    /// What this device's driver needs done differently (`driver::Profile`).
    pub fn profile(&self) -> &'static dyn Profile {
        self.info.driver.profile()
    }

    /// Writes the pipeline cache to disk where it gained pipelines (a failure is a warning).
    pub fn save_pipeline_cache(&self) {
        let warning = self.cache.lock().expect("cache lock").save(&self.device);
        self.warnings.lock().expect("warnings lock").extend(warning);
    }

    /// What went wrong without stopping the work (an unreadable or corrupt pipeline cache),
    /// each said once.
    pub fn take_warnings(&self) -> Vec<crate::Warning> {
        std::mem::take(&mut *self.warnings.lock().expect("warnings lock"))
            .into_iter()
            .map(|m| crate::Warning::new(crate::WarningKind::PipelineCache, m))
            .collect()
    }

    /// A primary command buffer from the device's pool (resettable); free it with
    /// `free_command_buffer`.
    pub fn allocate_command_buffer(&self) -> Result<vk::CommandBuffer> {
        let info = vk::CommandBufferAllocateInfo::default()
            .command_pool(self.command_pool)
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(1);
        // SAFETY: the pool is this device's and lives as long as `self`; pool access is
        // externally synchronised by use: a Gpu records and submits on one thread at a time
        // (see `Gpu`).
        Ok(unsafe { self.device.allocate_command_buffers(&info) }
            .map_err(vk_err("vkAllocateCommandBuffers"))?[0])
    }

    /// Returns `cb` to the pool (it must not be pending). After a fault it is left alone: the
    /// device may still run it.
    pub fn free_command_buffer(&self, cb: vk::CommandBuffer) {
        if self.faulted() {
            return;
        }
        // SAFETY: `cb` came from this pool (`allocate_command_buffer`) and is not pending: every
        // submission here is waited for, and one that was not (a fault) returned above; one
        // thread at a time.
        unsafe { self.device.free_command_buffers(self.command_pool, &[cb]) };
    }

    /// A full memory barrier between compute work, indirect argument reads and transfers.
    pub fn barrier(&self, cb: vk::CommandBuffer) {
        let all = vk::PipelineStageFlags2::COMPUTE_SHADER
            | vk::PipelineStageFlags2::DRAW_INDIRECT
            | vk::PipelineStageFlags2::TRANSFER;
        let barrier = [vk::MemoryBarrier2::default()
            .src_stage_mask(all)
            .src_access_mask(
                vk::AccessFlags2::SHADER_STORAGE_WRITE | vk::AccessFlags2::TRANSFER_WRITE,
            )
            .dst_stage_mask(all)
            .dst_access_mask(
                vk::AccessFlags2::SHADER_STORAGE_READ
                    | vk::AccessFlags2::SHADER_STORAGE_WRITE
                    | vk::AccessFlags2::INDIRECT_COMMAND_READ
                    | vk::AccessFlags2::TRANSFER_READ
                    | vk::AccessFlags2::TRANSFER_WRITE,
            )];
        let dep = vk::DependencyInfo::default().memory_barriers(&barrier);
        // SAFETY: `cb` is one of this device's, recording (the caller's); synchronization2 is
        // enabled, and the stages and accesses are of a compute queue.
        unsafe { self.device.cmd_pipeline_barrier2(cb, &dep) };
    }

    /// Makes device writes visible to the host (a fence wait alone does not).
    pub fn barrier_to_host(&self, cb: vk::CommandBuffer) {
        let barrier = [vk::MemoryBarrier2::default()
            .src_stage_mask(
                vk::PipelineStageFlags2::COMPUTE_SHADER | vk::PipelineStageFlags2::TRANSFER,
            )
            .src_access_mask(
                vk::AccessFlags2::SHADER_STORAGE_WRITE | vk::AccessFlags2::TRANSFER_WRITE,
            )
            .dst_stage_mask(vk::PipelineStageFlags2::HOST)
            .dst_access_mask(vk::AccessFlags2::HOST_READ)];
        let dep = vk::DependencyInfo::default().memory_barriers(&barrier);
        // SAFETY: as in `barrier`: a recording command buffer of this device.
        unsafe { self.device.cmd_pipeline_barrier2(cb, &dep) };
    }

    /// Records one command buffer with `record`, submits it and waits (uploads, copies, layout
    /// changes); `what` names the work for the error message.
    pub fn run_once(&self, what: &str, record: impl FnOnce(vk::CommandBuffer)) -> Result<()> {
        let cb = self.allocate_command_buffer()?;
        let result = (|| {
            // SAFETY: `cb` is fresh from the pool, so in the initial state.
            unsafe {
                self.device
                    .begin_command_buffer(
                        cb,
                        &vk::CommandBufferBeginInfo::default()
                            .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT),
                    )
                    .map_err(vk_err("vkBeginCommandBuffer"))?;
            }
            record(cb);
            // SAFETY: `cb` is recording (begun above; `record` only adds commands).
            unsafe { self.device.end_command_buffer(cb) }.map_err(vk_err("vkEndCommandBuffer"))?;
            self.submit_and_wait(cb, what)
        })();
        self.free_command_buffer(cb);
        result
    }

    /// Submits and waits; `stage` names the work for the error message.
    pub fn submit_and_wait(&self, cb: vk::CommandBuffer, stage: &str) -> Result<()> {
        self.submit_and_wait_within(cb, stage, DEFAULT_FENCE_TIMEOUT)
    }

    /// `submit_and_wait` with a time bound: past it, or when the device is lost, a
    /// `DeviceFault` (the work may still be running).
    pub fn submit_and_wait_within(
        &self,
        cb: vk::CommandBuffer,
        stage: &str,
        timeout: std::time::Duration,
    ) -> Result<()> {
        let cbs = [vk::CommandBufferSubmitInfo::default().command_buffer(cb)];
        let submit = [vk::SubmitInfo2::default().command_buffer_infos(&cbs)];
        let what = |call: &str, r: vk::Result| vk_err(&format!("{call} ({stage})"))(r);
        if self.faulted() {
            return Err(crate::Error::DeviceFault(format!(
                "{stage}: the device stopped answering earlier"
            )));
        }
        let fault = |message: String| {
            self.faulted
                .store(true, std::sync::atomic::Ordering::SeqCst);
            Err(crate::Error::DeviceFault(message))
        };
        // SAFETY: the fence is not pending (each submission here waits for it, and after one
        // that was not, a fault, no submission gets here); `cb` is executable and is not freed
        // before the wait ends or faults (`free_command_buffer`); the queue is used from one
        // thread at a time (see `Gpu`).
        unsafe {
            self.device
                .reset_fences(&[self.fence])
                .map_err(|r| what("vkResetFences", r))?;
            self.device
                .queue_submit2(self.queue, &submit, self.fence)
                .map_err(|r| what("vkQueueSubmit2", r))?;
            match self
                .device
                .wait_for_fences(&[self.fence], true, timeout.as_nanos() as u64)
            {
                Ok(()) => {}
                Err(vk::Result::TIMEOUT) => {
                    return fault(format!(
                        "{stage} did not finish within {:.3} s",
                        timeout.as_secs_f64()
                    ))
                }
                Err(vk::Result::ERROR_DEVICE_LOST) => {
                    return fault(format!("the device was lost during {stage}"))
                }
                Err(r) => return Err(what("vkWaitForFences", r)),
            }
        }
        Ok(())
    }

    /// The first memory type allowed by the bit mask `bits` (a `VkMemoryRequirements`) that
    /// has all of `flags`.
    pub fn find_memory_type(&self, bits: u32, flags: vk::MemoryPropertyFlags) -> Option<u32> {
        (0..self.memory.memory_type_count).find(|&i| {
            bits & (1 << i) != 0
                && self.memory.memory_types[i as usize]
                    .property_flags
                    .contains(flags)
        })
    }
}

impl Drop for Gpu {
    fn drop(&mut self) {
        if self.faulted() {
            // The device may never finish (or may still run) the work that faulted: waiting
            // could hang and freeing could crash it, so everything is left to the process's end.
            return;
        }
        // SAFETY: after the idle wait no work is pending. The objects made on the device
        // (buffers, tables, kernels, binding tables, timestamps, acceleration structures) hold
        // a device handle, not a borrow of the Gpu: their owners drop them first (the wavefront
        // makes them from a `&Gpu` and drops them before it returns). What remains is the Gpu's
        // own, destroyed children first: cache, fence, pool, device, messenger, instance.
        unsafe {
            let _ = self.device.device_wait_idle();
            self.cache
                .get_mut()
                .expect("cache lock")
                .destroy(&self.device);
            self.device.destroy_fence(self.fence, None);
            self.device.destroy_command_pool(self.command_pool, None);
            self.device.destroy_device(None);
            if let Some((loader, messenger)) = self.debug.take() {
                loader.destroy_debug_utils_messenger(messenger, None);
            }
            self.instance.destroy_instance(None);
        }
    }
}
