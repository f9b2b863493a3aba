//! Every resource the stages bind, from one list (`LIST`): the WGSL binding declarations come
//! from it, and so do the tables and buffers of a render, in binding order.

use super::films::Films;
use super::layout::{self, SceneData, BDPT_VERTEX_BYTES};
use super::options::Plan;
use super::prelude::{COUNTERS, COUNTER_STRIDE, STRATEGY_KINDS};
use super::ray_query::TracedScene;
use crate::bvh::Bvh;
use crate::gpu::pipeline::{Binding, BindingKind};
use crate::gpu::{BindingTable, Buffer, Gpu, Resource, Table};
use crate::Result;

/// What the scene's tables are made from.
pub struct TableSources<'a> {
    pub data: &'a SceneData,
    /// The texels (`layout::copy_texels`).
    pub textures: &'a [crate::scene::Texture],
    pub bvh: &'a Bvh,
    pub wide_nodes: &'a [layout::GpuWideNode],
}

enum Contents {
    /// The scene-wide constants (`Params`), read-only.
    Params,
    /// A table of the scene's read-only data (src/gpu/table.rs), uploaded once; `layered`: a
    /// 2D array image (`Table::upload_layered`).
    Table {
        upload: fn(&Gpu, &str, &TableSources) -> Result<Table>,
        layered: bool,
    },
    /// Path state that the stages write and read as a table's rows (`Table::storage`), its
    /// row count from the plan.
    PathTable { rows: fn(&Plan) -> u64 },
    /// Path state, queues, counters or films: a storage buffer of `ty` elements, its size from
    /// the plan; host-visible where the host reads it between batches; `path_state` counts it
    /// in the stats' path-state memory.
    Buffer {
        ty: &'static str,
        bytes: fn(&Plan) -> u64,
        host: bool,
        path_state: bool,
    },
}

struct Entry {
    /// The WGSL name.
    name: &'static str,
    /// The debug name.
    label: &'static str,
    contents: Contents,
}

const fn table(
    name: &'static str,
    label: &'static str,
    upload: fn(&Gpu, &str, &TableSources) -> Result<Table>,
) -> Entry {
    table_entry(name, label, upload, false)
}

/// A table that may outgrow one 2D image (`Table::upload_layered`).
const fn layered_table(
    name: &'static str,
    label: &'static str,
    upload: fn(&Gpu, &str, &TableSources) -> Result<Table>,
) -> Entry {
    table_entry(name, label, upload, true)
}

const fn table_entry(
    name: &'static str,
    label: &'static str,
    upload: fn(&Gpu, &str, &TableSources) -> Result<Table>,
    layered: bool,
) -> Entry {
    Entry {
        name,
        label,
        contents: Contents::Table { upload, layered },
    }
}

const fn buffer(
    name: &'static str,
    label: &'static str,
    ty: &'static str,
    bytes: fn(&Plan) -> u64,
    path_state: bool,
) -> Entry {
    Entry {
        name,
        label,
        contents: Contents::Buffer {
            ty,
            bytes,
            host: false,
            path_state,
        },
    }
}

/// A buffer the host reads and resets between batches.
const fn host_buffer(
    name: &'static str,
    label: &'static str,
    ty: &'static str,
    bytes: fn(&Plan) -> u64,
) -> Entry {
    Entry {
        name,
        label,
        contents: Contents::Buffer {
            ty,
            bytes,
            host: true,
            path_state: false,
        },
    }
}

const V4: &str = "array<vec4<f32>>";
const U32: &str = "array<u32>";
const ATOMIC: &str = "array<atomic<u32>>";

fn n(p: &Plan) -> u64 {
    p.capacity as u64
}
/// bdpt has two rays per path (camera and light subpath).
fn rays_per_path(p: &Plan) -> u64 {
    if p.bdpt() {
        2
    } else {
        1
    }
}
/// bdpt: up to max_depth + 1 connections per path and path length.
fn connections_per_path(p: &Plan) -> u64 {
    if p.bdpt() {
        p.max_depth as u64 + 1
    } else {
        1
    }
}
/// bdpt subpath vertices: max_depth + 1 per subpath, two subpaths per path (fewer fit one
/// buffer than the others, so options::bdpt_max_paths sizes the wavefront by them).
fn bdpt_vertex_count(p: &Plan) -> u64 {
    2 * n(p) * (p.max_depth as u64 + 1)
}
/// `bytes` for bdpt, a placeholder of 16 bytes for the others.
fn bdpt_only(p: &Plan, bytes: u64) -> u64 {
    if p.bdpt() {
        bytes
    } else {
        16
    }
}

/// Vertex merging's hashed grid (shared/merge.wgsl): each slot's count and start (then end),
/// the sorted points and each point's slot; a placeholder of 16 bytes without merging.
fn merge_grid_bytes(p: &Plan) -> u64 {
    if p.merging().is_none() {
        return 16;
    }
    let (slots, points) = layout::merge_grid_size(p.pixels, p.max_depth);
    2 * (slots as u64 + points as u64) * 4
}

/// Rows of vertex merging's light vertices (`GpuMergePoint`s, one per grid point of the
/// iteration); one row without merging.
fn merge_point_rows(p: &Plan) -> u64 {
    if p.merging().is_none() {
        return 1;
    }
    let (_, points) = layout::merge_grid_size(p.pixels, p.max_depth);
    points as u64 * layout::MERGE_POINT_BYTES as u64 / 16
}

/// Every binding of the schedule but the films' (`films::Films`, which come after them), in
/// binding order.
const LIST: &[Entry] = &[
    Entry {
        name: "params",
        label: "params",
        contents: Contents::Params,
    },
    table("nodes", "bvh nodes", |g, l, s| {
        Table::upload(g, l, s.wide_nodes)
    }),
    table("triangles", "bvh triangles", |g, l, s| {
        Table::upload(g, l, &s.bvh.triangles)
    }),
    table("tri_info", "triangle vertices and materials", |g, l, s| {
        Table::upload(g, l, &s.data.tri_info)
    }),
    table("vertices", "vertices", |g, l, s| {
        Table::upload(g, l, &s.data.vertices)
    }),
    table("materials", "materials", |g, l, s| {
        Table::upload(g, l, &s.data.materials)
    }),
    table("textures", "textures", |g, l, s| {
        Table::upload(g, l, &s.data.textures)
    }),
    // The texels in up to TEXEL_IMAGES images of TEXEL_IMAGE_LAYERS layers (lavapipe binds no
    // image over 2 GiB).
    layered_table("texels0", "texels 0", |g, l, s| texel_table(g, l, s, 0)),
    layered_table("texels1", "texels 1", |g, l, s| texel_table(g, l, s, 1)),
    layered_table("texels2", "texels 2", |g, l, s| texel_table(g, l, s, 2)),
    layered_table("texels3", "texels 3", |g, l, s| texel_table(g, l, s, 3)),
    table("emitters", "emitters", |g, l, s| {
        Table::upload(g, l, &s.data.emitters)
    }),
    table("lights", "punctual lights", |g, l, s| {
        Table::upload(g, l, &s.data.lights)
    }),
    table("emitter_cdf", "emitter cdf", |g, l, s| {
        Table::upload(g, l, &s.data.emitter_cdf)
    }),
    table("emitter_of_triangle", "emitter of triangle", |g, l, s| {
        Table::upload(g, l, &s.data.emitter_of_triangle)
    }),
    table("environment", "environment map", |g, l, s| {
        Table::upload(g, l, &s.data.environment)
    }),
    table("environment_cdf", "environment map cdfs", |g, l, s| {
        Table::upload(g, l, &s.data.environment_cdf)
    }),
    buffer(
        "ray_origin",
        "ray origins",
        V4,
        |p| rays_per_path(p) * n(p) * 16,
        true,
    ),
    buffer(
        "ray_dir",
        "ray directions",
        V4,
        |p| rays_per_path(p) * n(p) * 16,
        true,
    ),
    buffer(
        "throughput",
        "throughput",
        V4,
        |p| rays_per_path(p) * n(p) * 16,
        true,
    ),
    buffer("radiance", "radiance", V4, |p| n(p) * 16, true),
    buffer(
        "prev_position",
        "previous vertices",
        V4,
        |p| n(p) * 16,
        true,
    ),
    buffer("hits", "hits", V4, |p| rays_per_path(p) * n(p) * 16, true),
    buffer(
        "ray_queue",
        "ray queues",
        U32,
        |p| 2 * rays_per_path(p) * n(p) * 4,
        true,
    ),
    buffer(
        "shadow_origin",
        "shadow ray origins",
        V4,
        |p| connections_per_path(p) * n(p) * 16,
        true,
    ),
    buffer(
        "shadow_dir",
        "shadow ray directions",
        V4,
        |p| connections_per_path(p) * n(p) * 16,
        true,
    ),
    buffer(
        "shadow_value",
        "shadow ray contributions",
        V4,
        |p| connections_per_path(p) * n(p) * 16,
        true,
    ),
    buffer(
        "counters",
        "queue counters",
        ATOMIC,
        |_| COUNTERS as u64 * COUNTER_STRIDE as u64 * 4,
        false,
    ),
    // Entries: 0 rays, 1 shadow rays, 2 + kind bdpt's strategy queues.
    buffer(
        "dispatch_args",
        "indirect dispatch arguments",
        U32,
        |_| (2 + STRATEGY_KINDS as u64) * 12,
        false,
    ),
    host_buffer("counter_totals", "counter totals", ATOMIC, |_| {
        COUNTERS as u64 * 4
    }),
    // The number of stages of the running batch that have finished (written between
    // dispatches), for the report of a device fault.
    host_buffer("stage_marker", "stage marker", U32, |_| 16),
    // The rays left for the next bounce after a piece of a deep pass (schedule::Piece).
    host_buffer("live_rays", "rays left in a pass", U32, |_| 16),
    // Paired tiles (Plan::paired): the (pixel, sample) pairs of a batch's tiles
    // (shared/tile.wgsl), written by the host before the batch.
    host_buffer("pixel_list", "the tiles' (pixel, sample) pairs", U32, |p| {
        if p.paired {
            super::run::listed_pairs(p) * 8
        } else {
            16
        }
    }),
    // Rows of 16 bytes: BDPT_VERTEX_ROWS per vertex (bdpt.wgsl's load_bdpt_vertex). A table,
    // not a buffer: bdpt_connect reads four vertices per strategy, and a table's row is one
    // fetch where a buffer's vec4 is four masked gathers on lavapipe.
    Entry {
        name: "bdpt_vertices",
        label: "bdpt subpath vertices",
        contents: Contents::PathTable {
            rows: |p| bdpt_only(p, bdpt_vertex_count(p) * BDPT_VERTEX_BYTES as u64) / 16,
        },
    },
    // Vertex merging's light vertices of the iteration (shared/merge.wgsl), which the grid
    // sorts and the merges read: a table, as the vertices they come from.
    Entry {
        name: "merge_points",
        label: "vertex merging's light vertices",
        contents: Contents::PathTable {
            rows: merge_point_rows,
        },
    },
    // Per camera subpath vertex, 1 where it is an area emitter or the environment (which s = 0
    // finds), for bdpt_enqueue: a word, where the vertex's row is a cache line per strategy.
    buffer(
        "bdpt_camera_emits",
        "bdpt camera vertices that emit",
        U32,
        |p| bdpt_only(p, bdpt_vertex_count(p) / 2 * 4),
        true,
    ),
    // Per subpath vertex, the MIS weights' sum over the strategies that would have sampled it
    // and the vertices before it (bdpt.wgsl's mis_weight).
    buffer(
        "bdpt_mis",
        "bdpt MIS partial sums",
        "array<f32>",
        |p| bdpt_only(p, bdpt_vertex_count(p) * 4),
        true,
    ),
    buffer(
        "bdpt_lengths",
        "bdpt subpath lengths",
        U32,
        |p| bdpt_only(p, 2 * n(p) * 4),
        true,
    ),
    host_buffer("strategy_counts", "bdpt strategy counts", ATOMIC, |p| {
        bdpt_only(p, 2 * layout::strategy_copy_words(p.max_depth) as u64 * 4)
    }),
    buffer(
        "merge_grid",
        "vertex merging's grid",
        ATOMIC,
        merge_grid_bytes,
        true,
    ),
    // Per path length k: at most one strategy of each of kinds 0-2 and k - 2 of kind 3 per path.
    buffer(
        "strategy_queue",
        "bdpt strategy queues",
        U32,
        |p| bdpt_only(p, connections_per_path(p) * n(p) * 4),
        true,
    ),
];

/// Texel image `k`, copied layer by layer from the scene's textures (no copy of them all).
fn texel_table(gpu: &Gpu, name: &str, s: &TableSources, k: u64) -> Result<Table> {
    let per_image = layout::TEXELS_PER_IMAGE * 4;
    let total: u64 = s.textures.iter().map(|t| t.texels.len() as u64 * 4).sum();
    let first = (k * per_image).min(total);
    let bytes = (total - first).min(per_image);
    Table::upload_layered(gpu, name, bytes, |from, dst| {
        layout::copy_texels(s.textures, first + from, dst)
    })
}

/// The WGSL bindings, in binding order (the declarations are generated from them): `LIST`'s,
/// then the buffers of `films` (the film's, then the AOV film's), then, where rays go through
/// ray queries, the ray-query traversal's.
pub fn bindings(films: &Films, ray_query: bool) -> Vec<Binding> {
    let extra = if ray_query {
        &super::ray_query::BINDINGS[..]
    } else {
        &[]
    };
    let film_types = std::iter::repeat_n(ATOMIC, films.film.buffers())
        .chain(std::iter::repeat_n(U32, films.aov.buffers()));
    LIST.iter()
        .map(|e| match &e.contents {
            Contents::Params => Binding {
                name: e.name,
                ty: "Params",
                kind: BindingKind::ReadOnly,
            },
            Contents::Table { layered, .. } => Binding {
                name: e.name,
                ty: if *layered {
                    "texture_storage_2d_array<rgba32uint, read>"
                } else {
                    "texture_storage_2d<rgba32uint, read>"
                },
                kind: BindingKind::Table,
            },
            Contents::PathTable { .. } => Binding {
                name: e.name,
                ty: "texture_storage_2d<rgba32uint, read_write>",
                kind: BindingKind::Table,
            },
            Contents::Buffer { ty, .. } => Binding {
                name: e.name,
                ty,
                kind: BindingKind::ReadWrite,
            },
        })
        .chain(films.names().zip(film_types).map(|(name, ty)| Binding {
            name,
            ty,
            kind: BindingKind::ReadWrite,
        }))
        .chain(extra.iter().copied())
        .collect()
}

/// The storage buffers every stage binds besides the films' (the ray-query traversal binds
/// none).
pub fn storage_buffers_besides_films() -> usize {
    LIST.iter()
        .filter(|e| matches!(e.contents, Contents::Params | Contents::Buffer { .. }))
        .count()
}

/// A render's tables and buffers, bound to the binding table.
pub struct Resources {
    pub table: BindingTable,
    buffers: Vec<(&'static str, Buffer)>,
    tables: Vec<Table>,
    /// The film's buffers (`Plan::films`), in pixel order.
    pub films: Vec<Buffer>,
    /// The AOV film's buffers, in pixel order (a placeholder where the render has no AOVs).
    pub aov_films: Vec<Buffer>,
    /// The device's acceleration structure, where rays are traced through it.
    traced: Option<TracedScene>,
    /// Bytes of path state (rays, queues, subpath vertices).
    pub path_state_bytes: u64,
}

impl Resources {
    /// `new` for `scene` as `data` describes it: its 4-wide BVH, its textures, and the device's
    /// acceleration structure where the plan traces ray queries. Also the wide BVH's depth,
    /// which the traversal's stack is sized by.
    pub fn for_scene(
        gpu: &Gpu,
        plan: &Plan,
        scene: &crate::scene::Scene,
        bvh: &Bvh,
        data: &SceneData,
    ) -> Result<(Resources, u32)> {
        let (wide_nodes, wide_depth) = layout::wide_bvh(bvh)?;
        let sources = TableSources {
            data,
            textures: &scene.textures,
            bvh,
            wide_nodes: &wide_nodes,
        };
        let traced = if plan.ray_query {
            Some(TracedScene::new(gpu, scene, bvh)?)
        } else {
            None
        };
        Ok((
            Resources::new(gpu, plan, data, &sources, traced)?,
            wide_depth,
        ))
    }

    /// Uploads the scene and allocates everything else for `plan`, in `LIST`'s order, and binds
    /// it, with `traced` where the rays go through the device's acceleration structure.
    pub fn new(
        gpu: &Gpu,
        plan: &Plan,
        data: &SceneData,
        sources: &TableSources,
        traced: Option<TracedScene>,
    ) -> Result<Resources> {
        let mut buffers = Vec::new();
        let mut tables = Vec::new();
        let mut path_state_bytes = 0;
        for e in LIST {
            match &e.contents {
                Contents::Params => {
                    buffers.push((e.name, Buffer::upload(gpu, e.label, &[data.params])?))
                }
                Contents::Table { upload, .. } => tables.push(upload(gpu, e.label, sources)?),
                Contents::PathTable { rows } => {
                    let t = Table::storage(gpu, e.label, rows(plan))?;
                    path_state_bytes += t.rows * 16;
                    tables.push(t);
                }
                Contents::Buffer {
                    bytes,
                    host,
                    path_state,
                    ..
                } => {
                    let b = Buffer::new(gpu, e.label, bytes(plan), *host)?;
                    if *path_state {
                        path_state_bytes += b.size;
                    }
                    buffers.push((e.name, b));
                }
            }
        }
        let split = |f: &super::films::Split, label: &str| -> Result<Vec<Buffer>> {
            (0..f.buffers())
                .map(|b| Buffer::new(gpu, &format!("{label} {b}"), f.bytes(b), false))
                .collect()
        };
        let films = split(&plan.films.film, "film")?;
        let aov_films = split(&plan.films.aov, "AOV film")?;
        let table = BindingTable::new(gpu, bindings(&plan.films, traced.is_some()))?;
        let out = Resources {
            table,
            buffers,
            tables,
            films,
            aov_films,
            traced,
            path_state_bytes,
        };
        let (mut b, mut t) = (out.buffers.iter(), out.tables.iter());
        let mut resources: Vec<Resource> = LIST
            .iter()
            .map(|e| match e.contents {
                Contents::Table { .. } | Contents::PathTable { .. } => {
                    Resource::Table(t.next().expect("a table"))
                }
                _ => Resource::Buffer(&b.next().expect("a buffer").1),
            })
            .chain(out.films.iter().chain(&out.aov_films).map(Resource::Buffer))
            .collect();
        if let Some(traced) = &out.traced {
            resources.push(Resource::Table(&traced.triangles));
            resources.push(Resource::AccelerationStructure(traced.accel.top));
        }
        out.table.bind(&resources);
        Ok(out)
    }

    /// The buffer bound as `name`.
    /// Bytes of the table bound as `name` (bdpt's subpath vertices, `bdpt_vertices`; vertex
    /// merging's light vertices, `merge_points`).
    pub fn table_bytes(&self, name: &str) -> u64 {
        let at = LIST.iter().filter(|e| {
            matches!(
                e.contents,
                Contents::Table { .. } | Contents::PathTable { .. }
            )
        });
        at.zip(&self.tables)
            .find(|(e, _)| e.name == name)
            .map_or(0, |(_, t)| t.rows * 16)
    }

    pub fn buffer(&self, name: &str) -> &Buffer {
        &self
            .buffers
            .iter()
            .find(|(n, _)| *n == name)
            .unwrap_or_else(|| panic!("no buffer {name} in the list"))
            .1
    }
}
