//! The full path x0 … xk of a connection or a merge, as `weight` takes it: each vertex's
//! densities from both sides, from the subpaths' stored `pdf_fwd` and `pdf_rev` and the few
//! that the technique changes (recomputed as bdpt's `mis_weight` does).

use super::super::bdpt::{direction, to_area, Endpoints, Vertex};
use super::weight::PathVertex;
use crate::scene::Scene;

/// The path of connection (s, t) of `light` and `camera`; `sampled` replaces y0 (s = 1,
/// t ≥ 2) or z0 (t = 1), as in `bdpt::mis_weight`.
pub fn connection(
    scene: &Scene,
    light: &[Vertex],
    camera: &[Vertex],
    s: usize,
    t: usize,
    sampled: &Vertex,
) -> Vec<PathVertex> {
    let e = Endpoints::of(scene, light, camera, s, t, sampled);
    let k = s + t - 1;
    let mut x = vec![PathVertex::default(); k + 1];
    for (i, xi) in x.iter_mut().enumerate().take(t) {
        let z = if i + 1 == t { e.pt } else { &camera[i] };
        *xi = PathVertex {
            from_camera: z.pdf_fwd,
            from_light: match t - i {
                1 => e.pt_rev,
                2 => e.pt_minus_rev,
                _ => z.pdf_rev,
            },
            specular: i + 1 < t && z.delta,
        };
    }
    for j in 0..s {
        let y = if j + 1 == s {
            e.qs.expect("s ≥ 1")
        } else {
            &light[j]
        };
        x[k - j] = PathVertex {
            from_camera: match s - j {
                1 => e.qs_rev,
                2 => e.qs_minus_rev,
                _ => y.pdf_rev,
            },
            from_light: y.pdf_fwd,
            specular: j + 1 < s && y.delta,
        };
    }
    x
}

/// The path of light vertex y_{s-1} (the last of `light`, s ≥ 2) merged into camera vertex
/// z_{t-1} (the last of `camera`, t ≥ 2): z0 … z_{t-1} y_{s-2} … y0, of s + t − 2 segments.
/// The merged vertex scatters through the camera vertex's BSDF, from the camera vertex's
/// position towards the camera side and from the light vertex's towards the light side.
pub fn merge(light: &[Vertex], camera: &[Vertex]) -> Vec<PathVertex> {
    let (s, t) = (light.len(), camera.len());
    let k = s + t - 2;
    let (z, y) = (&camera[t - 1], &light[s - 1]);
    let (to_camera, _) = direction(z, &camera[t - 2]);
    let (to_light, _) = direction(y, &light[s - 2]);
    // z_{t-2} sampled from the merged vertex reached from the light side, and y_{s-2} from it
    // reached from the camera side.
    let camera_side = to_area(z.it.bsdf_pdf(to_light, to_camera), z, &camera[t - 2]);
    let light_side = if light[s - 2].is_delta_light() {
        0.0
    } else {
        to_area(z.it.bsdf_pdf(to_camera, to_light), y, &light[s - 2])
    };
    let mut x = vec![PathVertex::default(); k + 1];
    for i in 0..t - 1 {
        let zi = &camera[i];
        x[i] = PathVertex {
            from_camera: zi.pdf_fwd,
            from_light: if i + 2 == t { camera_side } else { zi.pdf_rev },
            specular: zi.delta,
        };
    }
    x[t - 1] = PathVertex {
        from_camera: z.pdf_fwd,
        from_light: y.pdf_fwd,
        specular: false,
    };
    for (j, yj) in light.iter().enumerate().take(s - 1) {
        x[k - j] = PathVertex {
            from_camera: if j + 2 == s { light_side } else { yj.pdf_rev },
            from_light: yj.pdf_fwd,
            specular: yj.delta,
        };
    }
    x
}
