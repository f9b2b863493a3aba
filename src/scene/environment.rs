//! The environment: an emitter at infinity around the scene, constant or an equirectangular
//! HDR image, and its importance sampling.
//!
//! The image uses Mitsuba 3's mapping, so that references agree: for a unit direction d
//! pointing away from the scene (in the map's frame, after the rotation about +Y),
//! u = atan2(d.x, −d.z) / 2π (mod 1) and v = acos(d.y) / π. Texel (i, j) is a grid point at
//! u = (i + ½) / W, v = j / (H − 1): the top row lies on +Y, the bottom row on −Y, and values
//! between grid points are bilinear, wrapping in u.
//!
//! Sampling: a 2D piecewise-constant distribution over the grid's cells (between neighbouring
//! grid points), each weighted by the largest luminance of its four corners times its solid
//! angle (∫ sin θ dθ dφ), so every direction with radiance has a positive density. Within a
//! cell, φ and cos θ are uniform: the density per solid angle is constant in a cell.

use crate::sampling::{warp, Distribution1D};
use crate::{Error, Result};
use glam::Vec3;
use std::f32::consts::PI;
use std::path::Path;

/// Texels an environment map may have (the GPU's tables hold one 16-byte row per texel: 1 GiB).
pub const MAX_ENVIRONMENT_TEXELS: u64 = 1 << 26;

/// The environment: constant radiance, or an HDR map, at infinity.
#[derive(Clone, Debug)]
pub struct Environment {
    /// The constant radiance when there is no map; with a map, its mean over the sphere.
    pub radiance: Vec3,
    /// The equirectangular map, if any (otherwise the radiance is constant).
    pub map: Option<Box<EnvironmentMap>>,
}

/// An equirectangular radiance image and its sampling tables.
#[derive(Clone, Debug)]
pub struct EnvironmentMap {
    /// Map width in texels.
    pub width: u32,
    /// Map height in texels (rows of grid points, from +Y to −Y).
    pub height: u32,
    /// Radiance (scale applied), row-major, row 0 at +Y.
    pub texels: Vec<Vec3>,
    /// Rotation of the map about +Y, in radians (counter-clockwise seen from +Y).
    pub rotation: f32,
    /// Over the H − 1 rows of cells.
    pub rows: Distribution1D,
    /// Cdfs of the W cells of each row of cells, W + 1 entries each, one after the other.
    pub column_cdfs: Vec<f32>,
    /// The density per solid angle in each cell (row-major, (H − 1) × W): what sampling and
    /// `pdf` report, on both backends.
    pub cell_pdf: Vec<f32>,
}

/// Luminance of linear Rec. 709 RGB (Mitsuba's weights).
pub fn luminance(c: Vec3) -> f32 {
    0.212671 * c.x + 0.715160 * c.y + 0.072169 * c.z
}

impl Environment {
    /// A constant environment of `radiance`. (Light paths from it start on the disk of
    /// `Emitters::scene_radius`.)
    pub fn constant(radiance: Vec3) -> Self {
        Environment {
            radiance,
            map: None,
        }
    }

    /// An environment of `map`.
    pub fn of_map(map: EnvironmentMap) -> Self {
        Environment {
            radiance: map.mean_radiance(),
            map: Some(Box::new(map)),
        }
    }

    /// Radiance arriving from the direction `d` (unit, pointing away from the scene).
    pub fn radiance_from(&self, d: Vec3) -> Vec3 {
        match &self.map {
            None => self.radiance,
            Some(m) => m.radiance(d),
        }
    }

    /// A direction towards the environment and its density per solid angle.
    pub fn sample(&self, u: [f32; 2]) -> (Vec3, f32) {
        match &self.map {
            None => (warp::uniform_sphere(u), warp::UNIFORM_SPHERE_PDF),
            Some(m) => m.sample(u),
        }
    }

    /// The density per solid angle of `sample` returning `d`.
    pub fn pdf(&self, d: Vec3) -> f32 {
        match &self.map {
            None => warp::UNIFORM_SPHERE_PDF,
            Some(m) => m.pdf(d),
        }
    }

    /// Φ = π r² ∫ L dω: the flux through a disk of the scene's radius `r` from all directions,
    /// by the mean of RGB (for choosing among emitters by power).
    pub fn power(&self, scene_radius: f32) -> f64 {
        let (r, pi) = (scene_radius as f64, std::f64::consts::PI);
        pi * r * r * 4.0 * pi * super::emitters::weight(self.radiance) as f64
    }
}

impl EnvironmentMap {
    /// Reads an equirectangular image (OpenEXR, or Radiance `.hdr`), multiplies it by `scale`
    /// and rotates it by `rotation_degrees` about +Y. Negative, NaN or infinite texels become 0,
    /// counted in the returned warning.
    pub fn load(
        path: &Path,
        scale: f32,
        rotation_degrees: f32,
    ) -> Result<(EnvironmentMap, Option<super::Warning>)> {
        let bad = |message: String| Error::Image {
            path: path.to_path_buf(),
            message,
        };
        if !scale.is_finite() || scale <= 0.0 {
            return Err(Error::Settings(format!(
                "--environment-scale {scale} is not a positive number"
            )));
        }
        if !rotation_degrees.is_finite() {
            return Err(Error::Settings(format!(
                "--environment-rotation {rotation_degrees} is not a number of degrees"
            )));
        }
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        let too_large = |width: u64, height: u64| {
            bad(format!(
                "the environment map is {width}x{height}; at most {MAX_ENVIRONMENT_TEXELS} texels \
                 (8192x8192) are supported"
            ))
        };
        let (width, height, mut texels) = match ext.as_deref() {
            Some("exr") => {
                // The header first: refuse a map too large before reading its texels.
                if let Some((w, h)) = crate::io::image::exr_size(path) {
                    if w * h > MAX_ENVIRONMENT_TEXELS {
                        return Err(too_large(w, h));
                    }
                }
                let image = crate::io::image::read_exr(path)?;
                (image.width, image.height, image.pixels)
            }
            Some("hdr") => {
                let image = crate::io::image::read_hdr(path)?;
                (image.width, image.height, image.pixels)
            }
            _ => {
                return Err(bad(
                    "an environment map must be an OpenEXR (.exr) or Radiance (.hdr) image".into(),
                ))
            }
        };
        if width < 2 || height < 2 {
            return Err(bad(format!(
                "the environment map is {width}x{height}; it needs at least 2x2 texels"
            )));
        }
        if width as u64 * height as u64 > MAX_ENVIRONMENT_TEXELS {
            return Err(too_large(width as u64, height as u64));
        }
        let mut replaced = 0usize;
        for t in &mut texels {
            if !t.is_finite() || t.min_element() < 0.0 {
                *t = Vec3::ZERO;
                replaced += 1;
            }
            *t *= scale;
        }
        let warning = (replaced > 0).then(|| {
            super::Warning::new(
                super::WarningKind::InvalidValue,
                format!(
                    "{}: {replaced} texels were negative, NaN or infinite and are taken as 0",
                    path.display()
                ),
            )
        });
        let map = EnvironmentMap::new(width, height, texels, rotation_degrees.to_radians())
            .ok_or_else(|| bad("the environment map is black everywhere".into()))?;
        Ok((map, warning))
    }

    /// The map of `texels` (W × H, row 0 at +Y) and its sampling tables; None when it is black.
    pub fn new(width: u32, height: u32, texels: Vec<Vec3>, rotation: f32) -> Option<Self> {
        let (w, h) = (width as usize, height as usize);
        let mut cell_weight = vec![0.0f64; (h - 1) * w];
        for r in 0..h - 1 {
            for c in 0..w {
                let lum = corners(&texels, w, r, c)
                    .map(luminance)
                    .into_iter()
                    .fold(0.0f32, f32::max);
                cell_weight[r * w + c] = lum as f64 * cell_solid_angle(r, w, h);
            }
        }
        let row_weights: Vec<f64> = cell_weight.chunks(w).map(|row| row.iter().sum()).collect();
        let rows = Distribution1D::new(&row_weights)?;
        let mut column_cdfs = Vec::with_capacity((h - 1) * (w + 1));
        let mut cell_pdf = vec![0.0f32; (h - 1) * w];
        for r in 0..h - 1 {
            let row = &cell_weight[r * w..(r + 1) * w];
            let omega = cell_solid_angle(r, w, h);
            match Distribution1D::new(row) {
                Some(d) => {
                    column_cdfs.extend_from_slice(d.cdf());
                    for c in 0..w {
                        let p = rows.pmf(r) as f64 * d.pmf(c) as f64 / omega;
                        cell_pdf[r * w + c] = p as f32;
                    }
                }
                // A black row is never chosen; any cdf will do.
                None => column_cdfs.extend((0..=w).map(|i| i as f32 / w as f32)),
            }
        }
        Some(EnvironmentMap {
            width,
            height,
            texels,
            rotation,
            rows,
            column_cdfs,
            cell_pdf,
        })
    }

    /// ∫ L dω / 4π, by the cells' mean corners.
    fn mean_radiance(&self) -> Vec3 {
        let (w, h) = (self.width as usize, self.height as usize);
        let mut sum = glam::DVec3::ZERO;
        for r in 0..h - 1 {
            for c in 0..w {
                let mean = corners(&self.texels, w, r, c).iter().sum::<Vec3>() / 4.0;
                sum += mean.as_dvec3() * cell_solid_angle(r, w, h);
            }
        }
        (sum / (4.0 * std::f64::consts::PI)).as_vec3()
    }

    /// World direction to the map's frame (the inverse rotation about +Y).
    fn to_map(&self, d: Vec3) -> Vec3 {
        let (s, c) = self.rotation.sin_cos();
        Vec3::new(c * d.x - s * d.z, d.y, s * d.x + c * d.z)
    }

    fn to_world(&self, d: Vec3) -> Vec3 {
        let (s, c) = self.rotation.sin_cos();
        Vec3::new(c * d.x + s * d.z, d.y, -s * d.x + c * d.z)
    }

    /// The grid coordinates of world direction `d`: x in [−½, W − ½) (column units, wrapping),
    /// y in [0, H − 1] (row units).
    fn grid(&self, d: Vec3) -> (f32, f32) {
        let m = self.to_map(d);
        let u = (m.x.atan2(-m.z) / (2.0 * PI)).rem_euclid(1.0);
        let v = m.y.clamp(-1.0, 1.0).acos() / PI;
        (u * self.width as f32 - 0.5, v * (self.height - 1) as f32)
    }

    /// The cell (row, column) that holds grid point (x, y).
    fn cell(&self, x: f32, y: f32) -> (usize, usize) {
        let w = self.width as i64;
        let c = (x.floor() as i64).rem_euclid(w) as usize;
        let r = (y.floor().max(0.0) as usize).min(self.height as usize - 2);
        (r, c)
    }

    /// Radiance arriving from world direction `d` (unit, away from the scene), bilinear in
    /// the map.
    pub fn radiance(&self, d: Vec3) -> Vec3 {
        let (x, y) = self.grid(d);
        let (r, c) = self.cell(x, y);
        let (fx, fy) = (x - x.floor(), (y - r as f32).clamp(0.0, 1.0));
        let w = self.width as usize;
        let t = |row: usize, col: usize| self.texels[row * w + col % w];
        let top = t(r, c) * (1.0 - fx) + t(r, c + 1) * fx;
        let bottom = t(r + 1, c) * (1.0 - fx) + t(r + 1, c + 1) * fx;
        top * (1.0 - fy) + bottom * fy
    }

    /// Samples a unit world direction with `u`; returns it and its density per solid angle.
    pub fn sample(&self, u: [f32; 2]) -> (Vec3, f32) {
        let (w, h) = (self.width as usize, self.height as usize);
        let (r, _) = self.rows.sample(u[0]);
        let cdf = &self.column_cdfs[r * (w + 1)..(r + 1) * (w + 1)];
        let c = cdf.partition_point(|&x| x <= u[1]).clamp(1, w) - 1;
        // Reuse what is left of each number within its bin.
        let rc = self.rows.cdf();
        let fy = remap(u[0], rc[r], rc[r + 1]);
        let fx = remap(u[1], cdf[c], cdf[c + 1]);
        let phi = 2.0 * PI * ((c as f32 + 0.5 + fx) / w as f32);
        let (cos0, cos1) = (cell_cos(r, h) as f32, cell_cos(r + 1, h) as f32);
        let cos_theta = (cos0 - fy * (cos0 - cos1)).clamp(-1.0, 1.0);
        let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
        let m = Vec3::new(sin_theta * phi.sin(), cos_theta, -sin_theta * phi.cos());
        (self.to_world(m), self.cell_pdf[r * w + c])
    }

    /// The density per solid angle of `sample` returning unit world direction `d`.
    pub fn pdf(&self, d: Vec3) -> f32 {
        let (r, c) = self.cell_of(d);
        self.cell_pdf[r * self.width as usize + c]
    }

    /// The cell (row, column) direction `d` falls in.
    pub fn cell_of(&self, d: Vec3) -> (usize, usize) {
        let (x, y) = self.grid(d);
        self.cell(x, y)
    }
}

/// The texels at the four corners of cell (row `r`, column `c`) of a map `w` texels wide.
fn corners(texels: &[Vec3], w: usize, r: usize, c: usize) -> [Vec3; 4] {
    let c1 = (c + 1) % w;
    [r * w + c, r * w + c1, (r + 1) * w + c, (r + 1) * w + c1].map(|i| texels[i])
}

/// The solid angle of a cell of row `r` in a `w` × `h` map.
fn cell_solid_angle(r: usize, w: usize, h: usize) -> f64 {
    2.0 * std::f64::consts::PI / w as f64 * (cell_cos(r, h) - cell_cos(r + 1, h))
}

/// cos θ of grid row `j` of `h` (row 0 at θ = 0).
fn cell_cos(j: usize, h: usize) -> f64 {
    (std::f64::consts::PI * j as f64 / (h - 1) as f64).cos()
}

/// Where u lies in [lo, hi), as a fraction (clamped below 1).
fn remap(u: f32, lo: f32, hi: f32) -> f32 {
    if hi > lo {
        ((u - lo) / (hi - lo)).clamp(0.0, 0.99999994)
    } else {
        0.5
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn map(w: u32, h: u32, f: impl Fn(u32, u32) -> Vec3) -> EnvironmentMap {
        let texels = (0..h)
            .flat_map(|j| (0..w).map(move |i| (i, j)))
            .map(|(i, j)| f(i, j))
            .collect();
        EnvironmentMap::new(w, h, texels, 0.0).unwrap()
    }

    /// Texel (i, j) is read back at its own direction; the mapping is Mitsuba's.
    #[test]
    fn texels_sit_at_mitsubas_directions() {
        let m = map(8, 5, |i, j| Vec3::new(i as f32, j as f32, 1.0));
        // (At the poles every column is one direction.)
        for j in 1..4 {
            for i in 0..8 {
                let (u, v) = ((i as f32 + 0.5) / 8.0, j as f32 / 4.0);
                let (phi, theta) = (2.0 * PI * u, PI * v);
                let d = Vec3::new(
                    theta.sin() * phi.sin(),
                    theta.cos(),
                    -theta.sin() * phi.cos(),
                );
                let got = m.radiance(d);
                assert!(
                    (got - Vec3::new(i as f32, j as f32, 1.0))
                        .abs()
                        .max_element()
                        < 1e-3,
                    "{i},{j}: {got}"
                );
            }
        }
        // −Z is at u = 0 (half way between the last and first columns), +X at u = ¼.
        assert!((m.radiance(Vec3::NEG_Z).x - 3.5).abs() < 1e-3);
        let x = m.radiance(Vec3::X);
        assert!((x.x - 1.5).abs() < 1e-3 && (x.y - 2.0).abs() < 1e-3, "{x}");
    }

    /// The rotation turns the map about +Y: rotated by 90°, what was at −Z is at −X... and back.
    #[test]
    fn rotation_turns_the_map_about_y() {
        let m = map(16, 9, |i, j| Vec3::new(i as f32 + 1.0, j as f32, 0.0));
        let mut r = m.clone();
        r.rotation = 90f32.to_radians();
        for d in [Vec3::X, Vec3::NEG_Z, Vec3::new(0.3, 0.5, 0.8).normalize()] {
            let turned = r.to_world(d);
            assert!((r.radiance(turned) - m.radiance(d)).abs().max_element() < 1e-3);
            assert!((r.to_map(turned) - d).length() < 1e-6);
        }
        // Counter-clockwise seen from +Y: −Z turns to −X.
        assert!((r.to_world(Vec3::NEG_Z) - Vec3::NEG_X).length() < 1e-6);
    }

    /// Sampling returns the density `pdf` reports, and the density integrates to 1.
    #[test]
    fn sampled_density_is_the_reported_one() {
        let m = map(32, 17, |i, j| {
            Vec3::splat(((i * 7 + j * 3) % 5) as f32 + if (i, j) == (3, 4) { 100.0 } else { 0.0 })
        });
        // A sample on a cell's edge may round into its neighbour: a few may differ.
        let mut differ = 0;
        for k in 0..2000 {
            let u =
                crate::sampling::rng::pcg4d([k, 1, 2, 3]).map(crate::sampling::rng::to_unit_float);
            let (d, p) = m.sample([u[0], u[1]]);
            assert!((d.length() - 1.0).abs() < 1e-4);
            differ += ((p - m.pdf(d)).abs() > 1e-3 * p) as u32;
        }
        assert!(
            differ <= 10,
            "{differ} of 2000 samples report another density"
        );
        let total: f64 = m
            .cell_pdf
            .iter()
            .enumerate()
            .map(|(k, &p)| p as f64 * cell_solid_angle(k / 32, 32, 17))
            .sum();
        assert!((total - 1.0).abs() < 1e-4, "{total}");
    }
}
