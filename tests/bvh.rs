//! BVH queries equal brute force on random rays over several meshes; the node layout holds.

use glam::Vec3;
use pathwave::bvh::{self, traverse_brute_force, Bvh, BvhNode, Ray};
use pathwave::sampling::rng::{pcg4d, to_unit_float};

fn rand3(i: u32, k: u32) -> Vec3 {
    let u = pcg4d([i, k, 0xb, 0x17]).map(to_unit_float);
    Vec3::new(u[0], u[1], u[2])
}

fn soup(n: u32) -> Vec<[Vec3; 3]> {
    (0..n)
        .map(|i| {
            let c = rand3(i, 0) * 10.0 - 5.0;
            let s = 0.05 + rand3(i, 4).x;
            [0, 1, 2].map(|k| c + (rand3(i, k + 1) - 0.5) * s)
        })
        .collect()
}

fn grid(n: u32) -> Vec<[Vec3; 3]> {
    // A height field: many neighbouring, nearly coplanar triangles sharing edges.
    let h = |x: u32, z: u32| ((x as f32 * 0.3).sin() + (z as f32 * 0.2).cos()) * 0.5;
    let p = |x: u32, z: u32| Vec3::new(x as f32 / n as f32, h(x, z), z as f32 / n as f32);
    let mut t = Vec::new();
    for z in 0..n {
        for x in 0..n {
            t.push([p(x, z), p(x + 1, z), p(x + 1, z + 1)]);
            t.push([p(x, z), p(x + 1, z + 1), p(x, z + 1)]);
        }
    }
    t
}

fn coincident(n: u32) -> Vec<[Vec3; 3]> {
    // Many equilateral triangles centred on the origin in random planes: the SAH cannot
    // separate their centroids.
    (0..n)
        .map(|i| {
            let f = pathwave::sampling::warp::Frame::new((rand3(i, 20) - 0.5).normalize());
            let a = i as f32 * 0.1;
            [0.0f32, 1.0, 2.0].map(|k| {
                let th = a + k * std::f32::consts::TAU / 3.0;
                f.t * th.cos() + f.b * th.sin()
            })
        })
        .collect()
}

fn check_layout(bvh: &Bvh, n: usize) {
    assert_eq!(std::mem::size_of::<BvhNode>(), 32);
    let mut seen = vec![0u32; n];
    let mut stack = vec![(0usize, 0usize)];
    let mut max_depth = 0;
    while let Some((i, depth)) = stack.pop() {
        max_depth = max_depth.max(depth);
        let node = &bvh.nodes[i];
        let (lo, hi) = (Vec3::from(node.min), Vec3::from(node.max));
        if node.is_leaf() {
            for t in &bvh.triangles[node.left_or_first as usize..][..node.count as usize] {
                seen[t.scene_index as usize] += 1;
                let v0 = Vec3::from(t.v0);
                for p in [v0, v0 + Vec3::from(t.e1), v0 + Vec3::from(t.e2)] {
                    assert!(p.cmpge(lo - 1e-4).all() && p.cmple(hi + 1e-4).all());
                }
            }
        } else {
            let l = node.left_or_first as usize;
            for c in [l, l + 1] {
                let child = &bvh.nodes[c];
                assert!(
                    Vec3::from(child.min).cmpge(lo).all() && Vec3::from(child.max).cmple(hi).all()
                );
                stack.push((c, depth + 1));
            }
        }
    }
    assert!(
        seen.iter().all(|&c| c == 1),
        "every triangle in exactly one leaf"
    );
    assert!(
        max_depth < 64,
        "deeper than the traversal stack: {max_depth}"
    );
}

fn check_queries(name: &str, tris: &[[Vec3; 3]], min_hits: u32) {
    let bvh = bvh::build(tris);
    check_layout(&bvh, tris.len());
    let mut lo = Vec3::splat(f32::INFINITY);
    let mut hi = Vec3::splat(f32::NEG_INFINITY);
    for p in tris.iter().flatten() {
        lo = lo.min(*p);
        hi = hi.max(*p);
    }
    let (center, size) = ((lo + hi) * 0.5, (hi - lo).max_element());
    let mut hits = 0;
    for i in 0..3000u32 {
        // Rays from inside and outside the bounds, towards random points, some axis-aligned.
        let origin = center + (rand3(i, 10) - 0.5) * size * 1.5;
        let target = center + (rand3(i, 11) - 0.5) * size;
        let mut dir = (target - origin).normalize();
        if i % 10 == 0 {
            dir = [Vec3::X, -Vec3::Y, Vec3::Z][(i / 10 % 3) as usize];
        }
        let t_max = if i % 2 == 0 {
            f32::INFINITY
        } else {
            size * rand3(i, 12).x
        };
        let ray = Ray { origin, dir, t_max };
        let expect = traverse_brute_force(tris, &ray);
        let got = bvh.closest_hit(&ray);
        match (expect, got) {
            (None, None) => {}
            (Some(e), Some(g)) => {
                hits += 1;
                // The same triangle, or one at the same distance (shared edges).
                assert!(
                    e.triangle == g.triangle || (e.t - g.t).abs() <= 1e-5 * e.t.max(1.0),
                    "{name} ray {i}: brute force {e:?}, bvh {g:?}"
                );
            }
            (e, g) => panic!("{name} ray {i}: brute force {e:?}, bvh {g:?}"),
        }
        assert_eq!(
            bvh.any_hit(&ray),
            expect.is_some(),
            "{name} ray {i}: any hit"
        );
    }
    assert!(
        hits >= min_hits,
        "{name}: too few rays hit ({hits}) for the test to mean much"
    );
}

#[test]
fn random_soup_matches_brute_force() {
    check_queries("soup", &soup(3000), 300);
}

#[test]
fn height_field_matches_brute_force() {
    check_queries("grid", &grid(40), 300);
}

#[test]
fn coincident_centroids_match_brute_force() {
    check_queries("coincident", &coincident(500), 300);
}

#[test]
fn cornell_box_matches_brute_force() {
    let scene = pathwave::scene::Scene::load_sized(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/cornell.gltf"),
        64,
        64,
    )
    .unwrap();
    let tris: Vec<_> = (0..scene.triangle_count() as u32)
        .map(|t| scene.vertices(t))
        .collect();
    check_queries("cornell", &tris, 300);
}

#[test]
fn single_and_empty_inputs() {
    let one = soup(1);
    check_queries("one", &one, 20);
    let empty = bvh::build(&[]);
    let ray = Ray {
        origin: Vec3::ZERO,
        dir: Vec3::X,
        t_max: f32::INFINITY,
    };
    assert!(empty.closest_hit(&ray).is_none() && !empty.any_hit(&ray));
}

#[test]
fn sah_build_beats_a_median_split() {
    // The SAH cost of the build is below that of a tree built by plain median splits.
    let tris = soup(5000);
    let sah = bvh::build(&tris).sah_cost();
    let median = bvh::build_median(&tris).sah_cost();
    println!("SAH cost: binned SAH {sah:.2}, median split {median:.2}");
    assert!(
        sah < median,
        "binned SAH {sah} not better than median {median}"
    );
}
