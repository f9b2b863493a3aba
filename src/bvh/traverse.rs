//! CPU traversal: closest hit and any hit (shadow rays), with a fixed-size stack as on the GPU.

use super::{Bvh, BvhNode, BvhTriangle, Ray, TRIANGLE_ALPHA};
use glam::Vec3;

/// Deep enough for any tree the builder makes on scenes that fit in memory.
const STACK_SIZE: usize = 64;

/// A ray's intersection with a triangle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Distance along the ray, in multiples of `Ray::dir`.
    pub t: f32,
    /// Scene triangle index.
    pub triangle: u32,
    /// Barycentric of vertex 1.
    pub b1: f32,
    /// Barycentric of vertex 2 (the point is (1 − b1 − b2)·p0 + b1·p1 + b2·p2).
    pub b2: f32,
}

/// Entry distance of the ray into the box, or infinity when it misses within (0, t_max).
#[inline(always)]
fn slab(node: &BvhNode, origin: Vec3, inv_dir: Vec3, t_max: f32) -> f32 {
    let t0 = (Vec3::from(node.min) - origin) * inv_dir;
    let t1 = (Vec3::from(node.max) - origin) * inv_dir;
    let near = t0.min(t1).max_element().max(0.0);
    let far = t0.max(t1).min_element().min(t_max);
    if near <= far {
        near
    } else {
        f32::INFINITY
    }
}

/// Möller–Trumbore; both sides count (back faces occlude). Returns (t, b1, b2).
#[inline(always)]
pub fn intersect_triangle(tri: &BvhTriangle, ray: &Ray, t_max: f32) -> Option<(f32, f32, f32)> {
    let e1 = Vec3::from(tri.e1);
    let e2 = Vec3::from(tri.e2);
    let p = ray.dir.cross(e2);
    let det = e1.dot(p);
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let inv = 1.0 / det;
    let s = ray.origin - Vec3::from(tri.v0);
    let b1 = s.dot(p) * inv;
    if !(0.0..=1.0).contains(&b1) {
        return None;
    }
    let q = s.cross(e1);
    let b2 = ray.dir.dot(q) * inv;
    if b2 < 0.0 || b1 + b2 > 1.0 {
        return None;
    }
    let t = e2.dot(q) * inv;
    if t > 0.0 && t < t_max {
        Some((t, b1, b2))
    } else {
        None
    }
}

/// The ray's hit on `tri` within t_max, unless (with `ALPHA`) the triangle tests alpha and
/// `passes` lets the ray through there.
#[inline(always)]
fn stopping_hit<const ALPHA: bool>(
    tri: &BvhTriangle,
    ray: &Ray,
    t_max: f32,
    passes: &impl Fn(&Hit) -> bool,
) -> Option<Hit> {
    let (t, b1, b2) = intersect_triangle(tri, ray, t_max)?;
    let hit = Hit {
        t,
        triangle: tri.scene_index,
        b1,
        b2,
    };
    (!ALPHA || tri.flags & TRIANGLE_ALPHA == 0 || !passes(&hit)).then_some(hit)
}

fn safe_inverse(d: Vec3) -> Vec3 {
    // A zero component gives ±infinity, which the slab test handles; -0 keeps its sign.
    Vec3::ONE / d
}

impl Bvh {
    /// The closest intersection with t in (0, ray.t_max).
    pub fn closest_hit(&self, ray: &Ray) -> Option<Hit> {
        self.closest::<false>(ray, |_| false)
    }

    /// Whether anything intersects the ray with t in (0, ray.t_max).
    pub fn any_hit(&self, ray: &Ray) -> bool {
        self.any::<false>(ray, |_| false)
    }

    /// The closest intersection with t in (0, ray.t_max), where a hit on a TRIANGLE_ALPHA
    /// triangle counts only when `passes` says the ray does not pass it there.
    pub fn closest_hit_with(&self, ray: &Ray, passes: impl Fn(&Hit) -> bool) -> Option<Hit> {
        self.closest::<true>(ray, passes)
    }

    /// Whether anything intersects the ray with t in (0, ray.t_max) that the ray does not pass
    /// (`closest_hit_with`).
    pub fn any_hit_with(&self, ray: &Ray, passes: impl Fn(&Hit) -> bool) -> bool {
        self.any::<true>(ray, passes)
    }

    /// The traversals, with the alpha test compiled in or out (`ALPHA`): out of the plain ones,
    /// which measured 6% slower on the Cornell box with it in (a test that never passes).
    fn closest<const ALPHA: bool>(&self, ray: &Ray, passes: impl Fn(&Hit) -> bool) -> Option<Hit> {
        if self.triangles.is_empty() {
            return None;
        }
        let inv_dir = safe_inverse(ray.dir);
        let mut best: Option<Hit> = None;
        let mut t_max = ray.t_max;
        let mut stack = [0u32; STACK_SIZE];
        let mut sp = 0usize;
        let mut node = &self.nodes[0];
        if slab(node, ray.origin, inv_dir, t_max) == f32::INFINITY {
            return None;
        }
        loop {
            if node.is_leaf() {
                let first = node.left_or_first as usize;
                for tri in &self.triangles[first..first + node.count as usize] {
                    if let Some(hit) = stopping_hit::<ALPHA>(tri, ray, t_max, &passes) {
                        t_max = hit.t;
                        best = Some(hit);
                    }
                }
            } else {
                let l = node.left_or_first as usize;
                let (a, b) = (&self.nodes[l], &self.nodes[l + 1]);
                let ta = slab(a, ray.origin, inv_dir, t_max);
                let tb = slab(b, ray.origin, inv_dir, t_max);
                let (near, far, t_near, t_far) = if ta <= tb {
                    (l, l + 1, ta, tb)
                } else {
                    (l + 1, l, tb, ta)
                };
                if t_near < f32::INFINITY {
                    if t_far < f32::INFINITY && sp < STACK_SIZE {
                        stack[sp] = far as u32;
                        sp += 1;
                    }
                    node = &self.nodes[near];
                    continue;
                }
            }
            // Pop, skipping nodes that start beyond the closest hit so far.
            loop {
                if sp == 0 {
                    return best;
                }
                sp -= 1;
                let n = &self.nodes[stack[sp] as usize];
                if slab(n, ray.origin, inv_dir, t_max) < f32::INFINITY {
                    node = n;
                    break;
                }
            }
        }
    }

    fn any<const ALPHA: bool>(&self, ray: &Ray, passes: impl Fn(&Hit) -> bool) -> bool {
        if self.triangles.is_empty() {
            return false;
        }
        let inv_dir = safe_inverse(ray.dir);
        let t_max = ray.t_max;
        let mut stack = [0u32; STACK_SIZE];
        let mut sp = 0usize;
        stack[sp] = 0;
        sp += 1;
        while sp > 0 {
            sp -= 1;
            let node = &self.nodes[stack[sp] as usize];
            if slab(node, ray.origin, inv_dir, t_max) == f32::INFINITY {
                continue;
            }
            if node.is_leaf() {
                let first = node.left_or_first as usize;
                for tri in &self.triangles[first..first + node.count as usize] {
                    if stopping_hit::<ALPHA>(tri, ray, t_max, &passes).is_some() {
                        return true;
                    }
                }
            } else if sp + 2 <= STACK_SIZE {
                stack[sp] = node.left_or_first;
                stack[sp + 1] = node.left_or_first + 1;
                sp += 2;
            }
        }
        false
    }
}

/// The closest hit by testing every triangle: the oracle for the traversal tests.
pub fn traverse_brute_force(triangles: &[[Vec3; 3]], ray: &Ray) -> Option<Hit> {
    let mut best: Option<Hit> = None;
    for (i, [a, b, c]) in triangles.iter().enumerate() {
        let tri = BvhTriangle {
            v0: a.to_array(),
            scene_index: i as u32,
            e1: (*b - *a).to_array(),
            e2: (*c - *a).to_array(),
            ..Default::default()
        };
        let t_max = best.map_or(ray.t_max, |h| h.t);
        if let Some((t, b1, b2)) = intersect_triangle(&tri, ray, t_max) {
            best = Some(Hit {
                t,
                triangle: i as u32,
                b1,
                b2,
            });
        }
    }
    best
}
