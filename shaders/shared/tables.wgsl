// Tables (src/gpu/table.rs): the scene's read-only data as rows of 16 bytes in rgba32uint storage
// images, row i at texel (i % TABLE_WIDTH, i / TABLE_WIDTH). lavapipe vectorises storage-image
// loads, where it loops over the lanes for every storage-buffer load. Each loader below reads the
// rows of one struct of shared/types.wgsl (the same bytes as in Rust).

fn table_row(table: texture_storage_2d<rgba32uint, read>, i: u32) -> vec4<u32> {
    return textureLoad(table, vec2<u32>(i % TABLE_WIDTH, i / TABLE_WIDTH));
}

fn table_vec4(table: texture_storage_2d<rgba32uint, read>, i: u32) -> vec4<f32> {
    return bitcast<vec4<f32>>(table_row(table, i));
}

// Entry i of a table of 32-bit values, four to a row.
fn table_word(table: texture_storage_2d<rgba32uint, read>, i: u32) -> u32 {
    return table_row(table, i / 4u)[i % 4u];
}

fn load_wide_node(i: u32) -> WideNode {
    let r = 7u * i;
    return WideNode(table_vec4(nodes, r), table_vec4(nodes, r + 1u), table_vec4(nodes, r + 2u), table_vec4(nodes, r + 3u), table_vec4(nodes, r + 4u), table_vec4(nodes, r + 5u), table_row(nodes, r + 6u));
}

fn load_triangle(i: u32) -> BvhTriangle {
    let a = table_row(triangles, 3u * i);
    let b = table_row(triangles, 3u * i + 1u);
    let c = table_row(triangles, 3u * i + 2u);
    return BvhTriangle(bitcast<vec3<f32>>(a.xyz), a.w, bitcast<vec3<f32>>(b.xyz), b.w, bitcast<vec3<f32>>(c.xyz), c.w);
}

fn vertex_position(i: u32) -> vec4<f32> {
    return table_vec4(vertices, 3u * i);
}

// Without vertex colours in the scene, every colour is white and its row is not loaded.
fn load_vertex(i: u32) -> Vertex {
    var color = vec4<f32>(1.0);
    if SCENE_HAS_VERTEX_COLORS {
        color = table_vec4(vertices, 3u * i + 2u);
    }
    return Vertex(table_vec4(vertices, 3u * i), table_vec4(vertices, 3u * i + 1u), color);
}

// Material `i` without its emission (row 1), which shading does not read: every table row costs
// a fetch call on lavapipe.
fn load_surface_material(i: u32) -> Material {
    let c = table_row(materials, 3u * i + 2u);
    return Material(table_vec4(materials, 3u * i), vec4<f32>(0.0), bitcast<i32>(c.x), c.y, c.z, c.w);
}

fn load_texture(i: u32) -> Texture {
    let r = table_row(textures, i);
    return Texture(r.x, r.y, r.z, r.w);
}

fn load_emitter(i: u32) -> Emitter {
    let a = table_row(emitters, 2u * i);
    return Emitter(a.x, a.y, bitcast<f32>(a.z), bitcast<f32>(a.w), table_vec4(emitters, 2u * i + 1u));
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
