//! Node animation: every channel of the animations shown, evaluated at the loader's time into
//! the nodes' local transforms and morph weights (the `Pose` that `visit` and the skins read).
//!
//! Samplers interpolate as the glTF 2.0 spec's Appendix C says: STEP holds a key, LINEAR lerps
//! (slerps rotations, shortest path), CUBICSPLINE is the Hermite spline with the keys' in and out
//! tangents scaled by the interval. Before the first key and after the last the value is held.
//!
//! Which animations are shown: a file's animations are often alternative takes of the same
//! rig (Fox: Survey, Walk, Run, each moving every joint), which viewers play one at a time,
//! the first by default; applying them all in order would show the last, and blending them is
//! no pose anyone made. Others animate separate objects (a truck's wheels and its doors) and
//! belong together. So animation 0 is shown, and so is every later one that animates nothing
//! (no node and property) an animation already shown animates; the others are named in a
//! warning.

use super::{Loader, MAX_NODE_DEPTH};
use crate::scene::accessors::{self, Usage};
use crate::scene::WarningKind;
use crate::Result;
use glam::{Mat4, Quat, Vec3};
use gltf::animation::{Interpolation, Property};
use std::collections::BTreeSet;

/// The nodes' transforms and morph weights at the loader's time.
#[derive(Default)]
pub(super) struct Pose {
    /// Each node's local transform (the file's where no channel animates it).
    local: Vec<Mat4>,
    /// Each node's world transform (the product along its parents), for the skins' joints.
    world: Vec<Mat4>,
    /// The morph target weights a channel animates, by node.
    weights: Vec<Option<Vec<f32>>>,
}

impl Pose {
    /// `node`'s local transform at the time.
    pub(super) fn local(&self, node: &gltf::Node) -> Mat4 {
        self.local
            .get(node.index())
            .copied()
            .unwrap_or_else(|| Mat4::from_cols_array_2d(&node.transform().matrix()))
    }

    /// Node `index`'s world transform at the time.
    pub(super) fn world(&self, index: usize) -> Mat4 {
        self.world.get(index).copied().unwrap_or(Mat4::IDENTITY)
    }

    /// The morph weights an animation gives `node` at the time, if one animates them.
    pub(super) fn weights(&self, node: &gltf::Node) -> Option<&[f32]> {
        self.weights.get(node.index())?.as_deref()
    }
}

/// A node's translation, rotation and scale.
#[derive(Clone, Copy)]
struct Trs {
    translation: Vec3,
    rotation: Quat,
    scale: Vec3,
}

/// One sampler's keys, read and checked.
struct Keys {
    times: Vec<f32>,
    /// Each key's floats (CUBICSPLINE: in-tangent, value, out-tangent), `width` per element.
    values: Vec<f32>,
    width: usize,
    interpolation: Interpolation,
}

impl Keys {
    /// Element `which` (0 in-tangent, 1 value, 2 out-tangent for CUBICSPLINE) of key `k`.
    fn element(&self, k: usize, which: usize) -> &[f32] {
        let w = self.width;
        let start = match self.interpolation {
            Interpolation::CubicSpline => (3 * k + which) * w,
            _ => k * w,
        };
        &self.values[start..start + w]
    }

    /// The value at time `t`; `rotation` slerps LINEAR keys and normalises the result.
    fn sample(&self, t: f32, rotation: bool) -> Vec<f32> {
        let n = self.times.len();
        if n == 1 || t <= self.times[0] {
            return self.element(0, 1).to_vec();
        }
        if t >= self.times[n - 1] {
            return self.element(n - 1, 1).to_vec();
        }
        // times[k] <= t < times[k + 1]
        let k = self.times.partition_point(|&x| x <= t) - 1;
        let dt = self.times[k + 1] - self.times[k];
        let s = (t - self.times[k]) / dt;
        let (a, b) = (self.element(k, 1), self.element(k + 1, 1));
        let out: Vec<f32> = match self.interpolation {
            Interpolation::Step => a.to_vec(),
            Interpolation::Linear if rotation => {
                let q = quat(a).slerp(quat(b), s);
                return q.to_array().to_vec();
            }
            Interpolation::Linear => a.iter().zip(b).map(|(x, y)| x + (y - x) * s).collect(),
            Interpolation::CubicSpline => {
                let (s2, s3) = (s * s, s * s * s);
                let (out_a, in_b) = (self.element(k, 2), self.element(k + 1, 0));
                (0..self.width)
                    .map(|i| {
                        (2.0 * s3 - 3.0 * s2 + 1.0) * a[i]
                            + (s3 - 2.0 * s2 + s) * dt * out_a[i]
                            + (-2.0 * s3 + 3.0 * s2) * b[i]
                            + (s3 - s2) * dt * in_b[i]
                    })
                    .collect()
            }
        };
        if rotation {
            let q = quat(&out);
            let q = if q.length() > 1e-12 {
                q.normalize()
            } else {
                quat(a)
            };
            return q.to_array().to_vec();
        }
        out
    }
}

/// A unit quaternion from xyzw floats (checked non-zero when read).
fn quat(v: &[f32]) -> Quat {
    Quat::from_xyzw(v[0], v[1], v[2], v[3]).normalize()
}

/// How errors and warnings name an animation.
fn animation_label(animation: &gltf::Animation) -> String {
    match animation.name() {
        Some(n) => format!("animation {} '{n}'", animation.index()),
        None => format!("animation {}", animation.index()),
    }
}

/// The number of morph targets of `node`'s mesh (0 without a mesh).
fn morph_target_count(node: &gltf::Node) -> usize {
    node.mesh()
        .and_then(|m| m.primitives().next())
        .map_or(0, |p| p.morph_targets().count())
}

impl Loader<'_> {
    /// The pose at `self.options.time` of the animations shown (see the module's comment).
    pub(super) fn evaluate_animations(&mut self, document: &gltf::Document) -> Result<Pose> {
        let nodes: Vec<gltf::Node> = document.nodes().collect();
        let mut trs: Vec<Option<Trs>> = vec![None; nodes.len()];
        let mut weights: Vec<Option<Vec<f32>>> = vec![None; nodes.len()];
        let shown = self.shown_animations(document);
        for animation in document.animations() {
            if !shown.contains(&animation.index()) {
                continue;
            }
            for channel in animation.channels() {
                let node = channel.target().node();
                let property = channel.target().property();
                let width = match property {
                    Property::Rotation => 4,
                    Property::MorphTargetWeights => morph_target_count(&node),
                    _ => 3,
                };
                if width == 0 {
                    self.warn(
                        WarningKind::InvalidValue,
                        format!(
                            "{} channel {}: it animates the morph weights of node {}, whose mesh has no morph targets; it is ignored",
                            animation_label(&animation),
                            channel.index(),
                            node.index()
                        ),
                    );
                    continue;
                }
                let keys = self.read_keys(&animation, &channel.sampler(), property, width)?;
                let rotation = property == Property::Rotation;
                let value = keys.sample(self.options.time, rotation);
                let i = node.index();
                let pose = trs[i].get_or_insert_with(|| {
                    let (t, r, s) = node.transform().decomposed();
                    Trs {
                        translation: Vec3::from(t),
                        rotation: Quat::from_array(r),
                        scale: Vec3::from(s),
                    }
                });
                match property {
                    Property::Translation => pose.translation = Vec3::from_slice(&value),
                    Property::Rotation => pose.rotation = quat(&value),
                    Property::Scale => pose.scale = Vec3::from_slice(&value),
                    Property::MorphTargetWeights => weights[i] = Some(value),
                }
            }
        }
        let local: Vec<Mat4> = nodes
            .iter()
            .zip(&trs)
            .map(|(node, trs)| match trs {
                Some(p) => {
                    Mat4::from_scale_rotation_translation(p.scale, p.rotation, p.translation)
                }
                None => Mat4::from_cols_array_2d(&node.transform().matrix()),
            })
            .collect();
        let world = world_transforms(&nodes, &local);
        Ok(Pose {
            local,
            world,
            weights,
        })
    }

    /// The animations shown: 0, and every later one whose targets no animation shown has.
    fn shown_animations(&mut self, document: &gltf::Document) -> BTreeSet<usize> {
        let mut shown = BTreeSet::new();
        let mut targets = BTreeSet::new();
        let mut hidden = Vec::new();
        for animation in document.animations() {
            let mine: BTreeSet<(usize, String)> = animation
                .channels()
                .map(|c| {
                    let t = c.target();
                    (t.node().index(), format!("{:?}", t.property()))
                })
                .collect();
            if mine.is_disjoint(&targets) {
                shown.insert(animation.index());
                targets.extend(mine);
            } else {
                hidden.push(animation_label(&animation));
            }
        }
        if !hidden.is_empty() {
            let first = document.animations().next().map(|a| animation_label(&a));
            let verb = if hidden.len() == 1 {
                "animates"
            } else {
                "animate"
            };
            self.warn(
                WarningKind::UnsupportedFeature,
                format!(
                    "{} {verb} what {} animates: alternative takes, of which pathwave shows the first",
                    hidden.join(", "),
                    first.unwrap_or_default()
                ),
            );
        }
        shown
    }

    /// Sampler `sampler`'s keys for `property`, `width` floats per element: its accessors
    /// checked, its times finite and increasing, its values finite and its rotations non-zero.
    fn read_keys(
        &self,
        animation: &gltf::Animation,
        sampler: &gltf::animation::Sampler,
        property: Property,
        width: usize,
    ) -> Result<Keys> {
        let at = format!("{} sampler {}", animation_label(animation), sampler.index());
        let check = |acc: &gltf::Accessor, usage: &Usage| {
            accessors::check(acc, usage, &self.buffers).map_err(|m| self.err(format!("{at}: {m}")))
        };
        let (input, output) = (sampler.input(), sampler.output());
        check(&input, &accessors::ANIMATION_INPUT)?;
        check(
            &output,
            match property {
                Property::Translation | Property::Scale => &accessors::ANIMATION_VEC3,
                Property::Rotation => &accessors::ANIMATION_ROTATION,
                Property::MorphTargetWeights => &accessors::ANIMATION_WEIGHTS,
            },
        )?;
        let times = accessors::read_scalars(&input, &self.buffers);
        let values: Vec<f32> = match property {
            Property::Rotation => accessors::read_floats::<4>(&output, &self.buffers).concat(),
            Property::MorphTargetWeights => accessors::read_scalars(&output, &self.buffers),
            _ => accessors::read_floats::<3>(&output, &self.buffers).concat(),
        };
        let interpolation = sampler.interpolation();
        let keys = Keys {
            times,
            values,
            width,
            interpolation,
        };
        self.check_keys(&at, &keys, property)?;
        Ok(keys)
    }

    /// An error unless `keys` are finite, increasing, as many as their values say and (for
    /// rotations) non-zero quaternions.
    fn check_keys(&self, at: &str, keys: &Keys, property: Property) -> Result<()> {
        let times = &keys.times;
        if let Some(i) = times.iter().position(|t| !t.is_finite()) {
            return Err(self.err(format!(
                "{at}: input time {i} is {}, not a finite number",
                times[i]
            )));
        }
        if let Some(i) = (1..times.len()).find(|&i| times[i] <= times[i - 1]) {
            return Err(self.err(format!(
                "{at}: input times must increase, but key {i} at {} s follows {} s",
                times[i],
                times[i - 1]
            )));
        }
        let per_key = match keys.interpolation {
            Interpolation::CubicSpline => 3 * keys.width,
            _ => keys.width,
        };
        if keys.values.len() != times.len() * per_key {
            return Err(self.err(format!(
                "{at}: {} keys of {:?} {property:?} need {} output values; it has {}",
                times.len(),
                keys.interpolation,
                times.len() * per_key,
                keys.values.len()
            )));
        }
        if keys.values.iter().any(|v| !v.is_finite()) {
            return Err(self.err(format!("{at}: an output value is not a finite number")));
        }
        if property == Property::Rotation {
            let zero = (0..times.len()).find(|&k| {
                let q = keys.element(k, 1);
                q.iter().map(|c| c * c).sum::<f32>() < 1e-24
            });
            if let Some(k) = zero {
                return Err(self.err(format!(
                    "{at}: the rotation of key {k} is a zero quaternion"
                )));
            }
        }
        Ok(())
    }
}

/// Every node's world transform from `local`, its parents' first: a node is the child of the
/// first node that lists it. A chain deeper than `MAX_NODE_DEPTH` (a cycle: `visit` refuses it
/// where the scene reaches it) stops there.
fn world_transforms(nodes: &[gltf::Node], local: &[Mat4]) -> Vec<Mat4> {
    let mut parent: Vec<Option<usize>> = vec![None; nodes.len()];
    for node in nodes {
        for child in node.children() {
            parent[child.index()].get_or_insert(node.index());
        }
    }
    (0..nodes.len())
        .map(|i| {
            let mut world = local[i];
            let mut at = i;
            for _ in 0..=MAX_NODE_DEPTH {
                match parent[at] {
                    Some(p) => {
                        world = local[p] * world;
                        at = p;
                    }
                    None => break,
                }
            }
            world
        })
        .collect()
}
