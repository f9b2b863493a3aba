//! Mesh primitives: their accessors checked and read, placed in the world by their node's
//! transform, and appended to the scene's vertex and triangle lists.

use super::Loader;
use crate::scene::{Scene, TextureRef, WarningKind};
use crate::Result;
use glam::{Mat3, Mat4, Vec2, Vec3, Vec4};
use gltf::mesh::Mode;

/// A primitive's vertex attributes as the file gives them (object space), non-finite values
/// replaced: a normal or tangent by 0 (the geometric normal is used), a texture coordinate by
/// 0, a colour by white.
struct Attributes {
    positions: Vec<Vec3>,
    normals: Option<Vec<Vec3>>,
    tangents: Option<Vec<Vec4>>,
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

/// A primitive's attributes placed in the world by its node's transform.
struct Placed<'a> {
    attributes: &'a Attributes,
    /// World-space positions.
    positions: Vec<Vec3>,
    /// The transform's linear part, for tangents.
    linear: Mat3,
    /// Its inverse transpose, for normals.
    normal_matrix: Mat3,
    /// The transform mirrors: triangles flip their winding, tangents their handedness.
    mirrored: bool,
    /// The material has a normal texture: the vertices need tangent frames.
    normal_mapped: bool,
}

impl Placed<'_> {
    fn new(attributes: &Attributes, world: Mat4, normal_mapped: bool) -> Placed<'_> {
        // Normals use the inverse transpose; a mirroring transform flips winding.
        let linear = Mat3::from_mat4(world);
        Placed {
            attributes,
            positions: attributes
                .positions
                .iter()
                .map(|p| world.transform_point3(*p))
                .collect(),
            linear,
            normal_matrix: linear.inverse().transpose(),
            mirrored: linear.determinant() < 0.0,
            normal_mapped,
        }
    }

    /// Vertex `i`'s world-space normal (the file has NORMAL).
    fn normal(&self, i: usize) -> Vec3 {
        let n = self.attributes.normals.as_ref().expect("NORMAL")[i];
        (self.normal_matrix * n).normalize_or_zero()
    }

    /// Vertex `i`'s tangent frame where a normal texture needs it and the file has TANGENT
    /// (else 0: generated from the texture coordinates, or not used). glTF's bitangent is
    /// cross(normal, tangent) · w.
    fn tangent(&self, i: usize) -> Vec4 {
        match (&self.attributes.tangents, self.normal_mapped) {
            (Some(t), true) => {
                let t = t[i];
                let sign = if t.w < 0.0 { -1.0 } else { 1.0 };
                let xyz = (self.linear * t.truncate()).normalize_or_zero();
                xyz.extend(if self.mirrored { -sign } else { sign })
            }
            _ => Vec4::ZERO,
        }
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
    /// Primitive `prim` of `mesh`, placed by its node's transform `world`, appended to the
    /// scene; triangles of zero area are skipped (and counted).
    pub(super) fn add_primitive(
        &mut self,
        mesh: &gltf::Mesh,
        prim: &gltf::Primitive,
        world: Mat4,
    ) -> Result<()> {
        let label = primitive_label(mesh, prim);
        let mode = self.check_primitive(&label, prim)?;
        let attributes = self.read_attributes(&label, prim)?;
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
        // Tangent frames where a normal texture needs them: TANGENT, or generated from the
        // texture coordinates (below).
        let normal_texture = self.scene.materials[material_index as usize].normal_texture;
        if normal_texture.is_some() {
            self.check_tangent_signs(&label, attributes.tangents.as_deref());
        }
        let placed = Placed::new(&attributes, world, normal_texture.is_some());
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
    /// trust; morph targets are a warning. Returns the primitive's mode.
    fn check_primitive(&mut self, label: &str, prim: &gltf::Primitive) -> Result<Mode> {
        use crate::scene::accessors::{self, COLOR, INDICES, NORMAL, POSITION, TANGENT, TEXCOORD};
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
        if prim.morph_targets().next().is_some() {
            self.warn(
                WarningKind::UnsupportedFeature,
                format!("{label}: morph targets are not supported; the base shape is used"),
            );
        }
        // Every accessor is checked before the reader trusts it.
        let uses = [
            (prim.get(&Semantic::Positions), &POSITION),
            (prim.get(&Semantic::Normals), &NORMAL),
            (prim.get(&Semantic::Tangents), &TANGENT),
            (prim.get(&Semantic::TexCoords(0)), &TEXCOORD),
            (prim.get(&Semantic::TexCoords(1)), &TEXCOORD),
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
        let buffers = &self.buffers;
        let reader = prim.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
        let positions: Vec<Vec3> = reader
            .read_positions()
            .ok_or_else(|| self.err(format!("{label}: has no POSITION attribute")))?
            .map(Vec3::from)
            .collect();
        if let Some(i) = positions.iter().position(|p| !p.is_finite()) {
            return Err(self.err(format!(
                "{label}: vertex {i} has a position that is not a finite number ({:?})",
                positions[i]
            )));
        }
        let mut dropped = Vec::new();
        let normals = reader.read_normals().map(|it| {
            let v = it.map(|n| Vec3::from(n).extend(0.0)).collect();
            replace_non_finite("NORMAL", v, Vec4::ZERO, &mut dropped)
                .into_iter()
                .map(Vec4::truncate)
                .collect()
        });
        let [uvs, uvs1] = [(0, "TEXCOORD_0"), (1, "TEXCOORD_1")].map(|(set, name)| {
            reader.read_tex_coords(set).map(|it| {
                let v = it
                    .into_f32()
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
        let tangents = reader.read_tangents().map(|it| {
            replace_non_finite(
                "TANGENT",
                it.map(Vec4::from).collect(),
                Vec4::ZERO,
                &mut dropped,
            )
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
