//! Mesh primitives: their accessors checked and read (dequantised where `KHR_mesh_quantization`
//! allows integers), displaced by their morph targets, placed in the world by their node's
//! transform or their skin, and appended to the scene's vertex and triangle lists.

use super::Loader;
use crate::scene::{Scene, TextureRef, WarningKind};
use crate::Result;
use glam::{Mat3, Mat4, Vec2, Vec3, Vec4};
use gltf::mesh::Mode;

/// A primitive's vertex attributes as the file gives them (object space), non-finite values
/// replaced: a normal or tangent by 0 (the geometric normal is used), a texture coordinate by
/// 0, a colour by white.
pub(super) struct Attributes {
    pub(super) positions: Vec<Vec3>,
    pub(super) normals: Option<Vec<Vec3>>,
    pub(super) tangents: Option<Vec<Vec4>>,
    uvs: Option<Vec<Vec2>>,
    uvs1: Option<Vec<Vec2>>,
    colors: Option<Vec<Vec4>>,
    /// Each attribute that had values that are not finite numbers, and how many.
    dropped: Vec<(&'static str, usize)>,
}

/// `values` with the non-finite ones replaced by `fallback`, counted in `dropped` under `name`.
fn replace_non_finite(
    name: &'static str,
    values: Vec<Vec4>,
    fallback: Vec4,
    dropped: &mut Vec<(&'static str, usize)>,
) -> Vec<Vec4> {
    let bad = values.iter().filter(|x| !x.is_finite()).count();
    if bad == 0 {
        return values;
    }
    dropped.push((name, bad));
    values
        .into_iter()
        .map(|x| if x.is_finite() { x } else { fallback })
        .collect()
}

impl Attributes {
    /// Why an attribute's count differs from POSITION's, if one does.
    fn count_mismatch(&self) -> Option<String> {
        let vertex_count = self.positions.len();
        [
            ("NORMAL", self.normals.as_ref().map(Vec::len)),
            ("TANGENT", self.tangents.as_ref().map(Vec::len)),
            ("TEXCOORD_0", self.uvs.as_ref().map(Vec::len)),
            ("TEXCOORD_1", self.uvs1.as_ref().map(Vec::len)),
            ("COLOR_0", self.colors.as_ref().map(Vec::len)),
        ]
        .into_iter()
        .find_map(|(name, len)| match len {
            Some(len) if len != vertex_count => Some(format!(
                "{name} has {len} entries but POSITION has {vertex_count}"
            )),
            _ => None,
        })
    }
}

/// Where a primitive's vertices go: all by their node's transform, or each by its own
/// (skinned).
pub(super) enum Transforms {
    Node(Mat4),
    PerVertex(Vec<Mat4>),
}

/// A transform's linear part (for tangents), its inverse transpose (for normals) and whether
/// it mirrors.
fn linear_parts(m: Mat4) -> (Mat3, Mat3, bool) {
    let linear = Mat3::from_mat4(m);
    (
        linear,
        linear.inverse().transpose(),
        linear.determinant() < 0.0,
    )
}

/// A primitive's attributes placed in the world by its transforms.
struct Placed<'a> {
    attributes: &'a Attributes,
    /// World-space positions.
    positions: Vec<Vec3>,
    /// World-space unit normals (or 0: the geometric normal is used), where the file has NORMAL.
    normals: Option<Vec<Vec3>>,
    /// World-space tangent frames where a normal texture needs them and the file has TANGENT.
    tangents: Option<Vec<Vec4>>,
    /// The transform mirrors (skinned: most vertices' do): triangles flip their winding.
    mirrored: bool,
}

impl Placed<'_> {
    fn new<'a>(
        attributes: &'a Attributes,
        transforms: &Transforms,
        normal_mapped: bool,
    ) -> Placed<'a> {
        // Normals use the inverse transpose; a mirroring transform flips winding and the
        // tangents' handedness. glTF's bitangent is cross(normal, tangent) · w.
        let count = attributes.positions.len();
        let node = match transforms {
            Transforms::Node(m) => Some((*m, linear_parts(*m))),
            Transforms::PerVertex(_) => None,
        };
        let frame = |i: usize| match (transforms, node) {
            (_, Some(f)) => f,
            (Transforms::PerVertex(m), None) => (m[i], linear_parts(m[i])),
            (Transforms::Node(m), None) => (*m, linear_parts(*m)),
        };
        let mut positions = Vec::with_capacity(count);
        let mut normals = attributes
            .normals
            .as_ref()
            .map(|_| Vec::with_capacity(count));
        let tangents_in = attributes.tangents.as_ref().filter(|_| normal_mapped);
        let mut tangents = tangents_in.map(|_| Vec::with_capacity(count));
        let mut mirrored_vertices = 0;
        for i in 0..count {
            let (m, (linear, normal_matrix, mirrored)) = frame(i);
            mirrored_vertices += mirrored as usize;
            positions.push(m.transform_point3(attributes.positions[i]));
            if let (Some(out), Some(n)) = (normals.as_mut(), attributes.normals.as_ref()) {
                out.push((normal_matrix * n[i]).normalize_or_zero());
            }
            if let (Some(out), Some(t)) = (tangents.as_mut(), tangents_in) {
                let sign = if t[i].w < 0.0 { -1.0 } else { 1.0 };
                let xyz = (linear * t[i].truncate()).normalize_or_zero();
                out.push(xyz.extend(if mirrored { -sign } else { sign }));
            }
        }
        Placed {
            attributes,
            positions,
            normals,
            tangents,
            mirrored: 2 * mirrored_vertices > count,
        }
    }

    /// Vertex `i`'s world-space normal (the file has NORMAL).
    fn normal(&self, i: usize) -> Vec3 {
        self.normals.as_ref().expect("NORMAL")[i]
    }

    /// Vertex `i`'s tangent frame where a normal texture needs it and the file has TANGENT
    /// (else 0: generated from the texture coordinates, or not used).
    fn tangent(&self, i: usize) -> Vec4 {
        self.tangents.as_ref().map_or(Vec4::ZERO, |t| t[i])
    }

    fn uv(&self, i: usize) -> Vec2 {
        self.attributes.uvs.as_ref().map_or(Vec2::ZERO, |u| u[i])
    }

    fn uv1(&self, i: usize) -> Vec2 {
        self.attributes.uvs1.as_ref().map_or(Vec2::ZERO, |u| u[i])
    }

    fn color(&self, i: usize) -> Vec4 {
        self.attributes.colors.as_ref().map_or(Vec4::ONE, |c| c[i])
    }
}

/// How warnings and errors name a primitive.
fn primitive_label(mesh: &gltf::Mesh, prim: &gltf::Primitive) -> String {
    match mesh.name() {
        Some(n) => format!("mesh {} '{n}' primitive {}", mesh.index(), prim.index()),
        None => format!("mesh {} primitive {}", mesh.index(), prim.index()),
    }
}

impl Loader<'_> {
    /// Primitive `prim` of `mesh` at `node`, morphed by `weights` and placed by its node's
    /// transform `world` or its node's skin, appended to the scene; triangles of zero area are
    /// skipped (and counted).
    pub(super) fn add_primitive(
        &mut self,
        node: &gltf::Node,
        mesh: &gltf::Mesh,
        prim: &gltf::Primitive,
        (world, weights): (Mat4, &[f32]),
    ) -> Result<()> {
        let label = primitive_label(mesh, prim);
        let mode = self.check_primitive(&label, prim)?;
        let mut attributes = self.read_attributes(&label, prim)?;
        self.apply_morph_targets(&label, prim, weights, &mut attributes)?;
        let transforms = match node.skin() {
            Some(skin) => {
                let n = attributes.positions.len();
                Transforms::PerVertex(self.skin_transforms(&label, &skin, prim, n, world)?)
            }
            None => Transforms::Node(world),
        };
        let triangles = self.read_triangles(&label, prim, mode, attributes.positions.len())?;
        for &(name, n) in &attributes.dropped {
            self.warn(
                WarningKind::InvalidValue,
                format!("{label}: {n} {name} values are not finite numbers; they are dropped"),
            );
        }
        // The chosen variant's material, else the primitive's own, else the default one.
        let material_index = match self.variant_materials.get(&(mesh.index(), prim.index())) {
            Some(&m) => m,
            None => prim
                .material()
                .index()
                .unwrap_or(self.scene.materials.len() - 1) as u32,
        };
        // Tangent frames where a normal texture (the base's or the coat's) needs them: TANGENT,
        // or generated from the texture coordinates (below).
        let normal_texture = self.scene.materials[material_index as usize].tangent_texture();
        if normal_texture.is_some() {
            self.check_tangent_signs(&label, attributes.tangents.as_deref());
        }
        let placed = Placed::new(&attributes, &transforms, normal_texture.is_some());
        let first_triangle = self.scene.triangles.len();
        let base = self.scene.positions.len() as u32;
        // Without NORMAL the spec asks for flat normals: each triangle gets vertices of its own.
        if attributes.normals.is_some() {
            for i in 0..attributes.positions.len() {
                self.push_vertex(&placed, i, placed.normal(i));
            }
        }
        for triangle in triangles {
            self.push_triangle(&placed, triangle, base, material_index);
        }
        if let (Some(r), None) = (normal_texture, &attributes.tangents) {
            generate_tangents(&mut self.scene, first_triangle, &r);
        }
        Ok(())
    }

    /// Refuses a primitive that is not made of triangles or whose accessors the reader cannot
    /// trust (the types `KHR_mesh_quantization` allows where the file uses it). Returns the
    /// primitive's mode.
    fn check_primitive(&mut self, label: &str, prim: &gltf::Primitive) -> Result<Mode> {
        use crate::scene::accessors::{self, *};
        use gltf::Semantic;
        let mode = prim.mode();
        if !matches!(
            mode,
            Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
        ) {
            return Err(self.err(format!(
                "{label}: primitive mode {mode:?} is not supported (only triangles)"
            )));
        }
        let [position, normal, tangent, texcoord] = if self.quantized {
            [
                &QUANTIZED_POSITION,
                &QUANTIZED_NORMAL,
                &QUANTIZED_TANGENT,
                &QUANTIZED_TEXCOORD,
            ]
        } else {
            [&POSITION, &NORMAL, &TANGENT, &TEXCOORD]
        };
        // Every accessor is checked before the reader trusts it.
        let uses = [
            (prim.get(&Semantic::Positions), position),
            (prim.get(&Semantic::Normals), normal),
            (prim.get(&Semantic::Tangents), tangent),
            (prim.get(&Semantic::TexCoords(0)), texcoord),
            (prim.get(&Semantic::TexCoords(1)), texcoord),
            (prim.get(&Semantic::Colors(0)), &COLOR),
            (prim.indices(), &INDICES),
        ];
        for (acc, usage) in uses {
            if let Some(acc) = acc {
                accessors::check(&acc, usage, &self.buffers)
                    .map_err(|m| self.err(format!("{label}: {m}")))?;
            }
        }
        Ok(mode)
    }

    /// The primitive's vertex attributes; an error for a position that is not finite or an
    /// attribute whose count is not POSITION's.
    fn read_attributes(&self, label: &str, prim: &gltf::Primitive) -> Result<Attributes> {
        use crate::scene::accessors::read_floats;
        use gltf::Semantic;
        let buffers = &self.buffers;
        let reader = prim.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
        let positions: Vec<Vec3> = prim
            .get(&Semantic::Positions)
            .map(|acc| read_floats::<3>(&acc, buffers))
            .ok_or_else(|| self.err(format!("{label}: has no POSITION attribute")))?
            .into_iter()
            .map(Vec3::from)
            .collect();
        if let Some(i) = positions.iter().position(|p| !p.is_finite()) {
            return Err(self.err(format!(
                "{label}: vertex {i} has a position that is not a finite number ({:?})",
                positions[i]
            )));
        }
        let mut dropped = Vec::new();
        let normals = prim.get(&Semantic::Normals).map(|acc| {
            let v = read_floats::<3>(&acc, buffers)
                .into_iter()
                .map(|n| Vec3::from(n).extend(0.0))
                .collect();
            replace_non_finite("NORMAL", v, Vec4::ZERO, &mut dropped)
                .into_iter()
                .map(Vec4::truncate)
                .collect()
        });
        let [uvs, uvs1] = [(0, "TEXCOORD_0"), (1, "TEXCOORD_1")].map(|(set, name)| {
            prim.get(&Semantic::TexCoords(set)).map(|acc| {
                let v = read_floats::<2>(&acc, buffers)
                    .into_iter()
                    .map(|t| Vec4::new(t[0], t[1], 0.0, 0.0))
                    .collect();
                replace_non_finite(name, v, Vec4::ZERO, &mut dropped)
                    .into_iter()
                    .map(|t| t.truncate().truncate())
                    .collect()
            })
        });
        let colors = reader.read_colors(0).map(|it| {
            let v = it.into_rgba_f32().map(Vec4::from).collect();
            replace_non_finite("COLOR_0", v, Vec4::ONE, &mut dropped)
        });
        let tangents = prim.get(&Semantic::Tangents).map(|acc| {
            let v = read_floats::<4>(&acc, buffers)
                .into_iter()
                .map(Vec4::from)
                .collect();
            replace_non_finite("TANGENT", v, Vec4::ZERO, &mut dropped)
        });
        let attributes = Attributes {
            positions,
            normals,
            tangents,
            uvs,
            uvs1,
            colors,
            dropped,
        };
        match attributes.count_mismatch() {
            Some(why) => Err(self.err(format!("{label}: {why}"))),
            None => Ok(attributes),
        }
    }

    /// The primitive's triangles (from its indices, or its vertices in order), as indices into
    /// its `vertex_count` vertices; an error for an index out of range.
    fn read_triangles(
        &self,
        label: &str,
        prim: &gltf::Primitive,
        mode: Mode,
        vertex_count: usize,
    ) -> Result<Vec<[u32; 3]>> {
        let buffers = &self.buffers;
        let reader = prim.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
        let indices: Vec<u32> = match reader.read_indices() {
            Some(it) => it.into_u32().collect(),
            None => (0..vertex_count as u32).collect(),
        };
        if let Some(bad) = indices.iter().find(|&&i| i as usize >= vertex_count) {
            return Err(self.err(format!(
                "{label}: index {bad} is out of range (the primitive has {vertex_count} vertices)"
            )));
        }
        Ok(assemble_triangles(mode, &indices))
    }

    /// Appends vertex `i` of `placed` to the scene with `normal`.
    fn push_vertex(&mut self, placed: &Placed, i: usize, normal: Vec3) {
        let scene = &mut self.scene;
        scene.positions.push(placed.positions[i]);
        scene.normals.push(normal);
        scene.uvs.push(placed.uv(i));
        if self.uses_uv1 {
            scene.uvs1.push(placed.uv1(i));
        }
        scene.colors.push(placed.color(i));
        scene.tangents.push(placed.tangent(i));
    }

    /// Appends triangle `[a, b, c]` of `placed` (its vertices at `base` in the scene's lists,
    /// or, without NORMAL, flat-shaded vertices of its own), unless it has zero area.
    fn push_triangle(&mut self, placed: &Placed, [a, b, c]: [u32; 3], base: u32, material: u32) {
        let [a, b, c] = if placed.mirrored {
            [a, c, b]
        } else {
            [a, b, c]
        };
        let (pa, pb, pc) = (
            placed.positions[a as usize],
            placed.positions[b as usize],
            placed.positions[c as usize],
        );
        let ng = (pb - pa).cross(pc - pa);
        let area2 = ng.length();
        let longest2 = (pb - pa).length_squared().max((pc - pa).length_squared());
        if area2.is_nan() || area2 <= 1e-12 * longest2 {
            self.degenerate += 1;
            return;
        }
        let tri = if placed.attributes.normals.is_none() {
            let v = self.scene.positions.len() as u32;
            let n = ng / area2;
            for i in [a, b, c] {
                self.push_vertex(placed, i as usize, n);
            }
            [v, v + 1, v + 2]
        } else {
            [base + a, base + b, base + c]
        };
        self.scene.triangles.push(tri);
        self.scene.triangle_material.push(material);
    }

    /// Warns of the first TANGENT whose w is not ±1 (its sign is used).
    fn check_tangent_signs(&mut self, label: &str, tangents: Option<&[Vec4]>) {
        let Some(t) = tangents else { return };
        if let Some(i) = t.iter().position(|t| t.w.abs() != 1.0 || !t.is_finite()) {
            self.warn(
                WarningKind::InvalidValue,
                format!(
                    "{label}: TANGENT {i} is {:?}, whose w is not ±1; its sign is used",
                    t[i]
                ),
            );
        }
    }
}

/// Tangents of the vertices of triangles `first..` from their texture coordinates (the
/// per-triangle ∂p/∂u accumulated at each vertex, made orthogonal to its normal; w the
/// handedness of −∂p/∂v). Not MikkTSpace, which the mikktspace crate would give but which is not
/// among the crates this build can fetch: on a smooth mesh with continuous coordinates the two
/// differ little, at UV seams they may.
fn generate_tangents(scene: &mut Scene, first: usize, normal_texture: &TextureRef) {
    let mut dp_du = std::collections::HashMap::<u32, (Vec3, Vec3)>::new();
    // The coordinates the normal texture reads, transform included.
    let uv = |v: usize| {
        let uv1 = if scene.uses_uv1() {
            scene.uvs1[v]
        } else {
            Vec2::ZERO
        };
        normal_texture.uv([scene.uvs[v], uv1])
    };
    for tri in &scene.triangles[first..] {
        let [a, b, c] = tri.map(|i| i as usize);
        let (e1, e2) = (
            scene.positions[b] - scene.positions[a],
            scene.positions[c] - scene.positions[a],
        );
        let (d1, d2) = (uv(b) - uv(a), uv(c) - uv(a));
        let det = d1.x * d2.y - d2.x * d1.y;
        if det.abs() < 1e-20 || !det.is_finite() {
            continue; // degenerate coordinates: no direction to follow
        }
        let t = (e1 * d2.y - e2 * d1.y) / det;
        let bt = (e2 * d1.x - e1 * d2.x) / det;
        for v in *tri {
            let e = dp_du.entry(v).or_insert((Vec3::ZERO, Vec3::ZERO));
            e.0 += t;
            e.1 += bt;
        }
    }
    for (v, (t, bt)) in dp_du {
        let n = scene.normals[v as usize];
        let mut tangent = (t - n * n.dot(t)).normalize_or_zero();
        if tangent == Vec3::ZERO {
            tangent = crate::sampling::warp::Frame::new(n).t;
        }
        // glTF's texture v runs down the image and its normal textures' +y up it: the bitangent
        // cross(n, t) · w points along −∂p/∂v.
        let w = if n.cross(tangent).dot(bt) > 0.0 {
            -1.0
        } else {
            1.0
        };
        scene.tangents[v as usize] = tangent.extend(w);
    }
}

/// Triangle lists from triangles, strips or fans (strips alternate winding to keep it CCW).
fn assemble_triangles(mode: Mode, idx: &[u32]) -> Vec<[u32; 3]> {
    match mode {
        Mode::TriangleStrip => (2..idx.len())
            .map(|i| {
                if i % 2 == 0 {
                    [idx[i - 2], idx[i - 1], idx[i]]
                } else {
                    [idx[i - 1], idx[i - 2], idx[i]]
                }
            })
            .collect(),
        Mode::TriangleFan => (2..idx.len())
            .map(|i| [idx[0], idx[i - 1], idx[i]])
            .collect(),
        _ => idx.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(),
    }
}
