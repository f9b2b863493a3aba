// Tables (src/gpu/table.rs): the scene's read-only data as rows of 16 bytes in rgba32uint storage
// images, row i at texel (i % TABLE_WIDTH, i / TABLE_WIDTH). lavapipe vectorises storage-image
// loads, where it loops over the lanes for every storage-buffer load. The loaders of the shared
// structs' rows (load_wide_node, load_triangle, vertex_position, load_vertex,
// load_surface_material, load_texture, load_emitter) are generated into the prelude from the
// structs' Rust definitions (src/wavefront/layout.rs).

fn table_row(table: texture_storage_2d<rgba32uint, read>, i: u32) -> vec4<u32> {
    return textureLoad(table, vec2<u32>(i % TABLE_WIDTH, i / TABLE_WIDTH));
}

fn table_vec4(table: texture_storage_2d<rgba32uint, read>, i: u32) -> vec4<f32> {
    return bitcast<vec4<f32>>(table_row(table, i));
}

// Path state as a table's rows (Table::storage): bdpt's subpath vertices, which bdpt_connect
// reads four of per strategy; a row is one fetch where a storage buffer's vec4 is a masked
// gather per component. load_bdpt_vertex and store_bdpt_vertex are generated on these.
fn bdpt_row(i: u32) -> vec4<u32> {
    return textureLoad(bdpt_vertices, vec2<u32>(i % TABLE_WIDTH, i / TABLE_WIDTH));
}

fn store_bdpt_row(i: u32, value: vec4<u32>) {
    textureStore(bdpt_vertices, vec2<u32>(i % TABLE_WIDTH, i / TABLE_WIDTH), value);
}

// Vertex merging's light vertices (shared/merge.wgsl), path state as bdpt's vertices are:
// load_merge_point and store_merge_point are generated on these.
fn merge_point_row(i: u32) -> vec4<u32> {
    return textureLoad(merge_points, vec2<u32>(i % TABLE_WIDTH, i / TABLE_WIDTH));
}

fn store_merge_point_row(i: u32, value: vec4<u32>) {
    textureStore(merge_points, vec2<u32>(i % TABLE_WIDTH, i / TABLE_WIDTH), value);
}

// Entry i of a table of 32-bit values, four to a row.
fn table_word(table: texture_storage_2d<rgba32uint, read>, i: u32) -> u32 {
    return table_row(table, i / 4u)[i % 4u];
}

fn emitter_cdf_entry(i: u32) -> f32 {
    return bitcast<f32>(table_word(emitter_cdf, i));
}

// The area emitter of scene triangle `i`, or NOT_EMISSIVE.
fn emitter_of(i: u32) -> u32 {
    return table_word(emitter_of_triangle, i);
}

// Density of choosing area emitter `i` and a point on it, per unit area.
fn emitter_area_pdf(i: u32) -> f32 {
    let e = load_emitter(i);
    return e.pdf_select / e.area;
}
