//! A hashed uniform grid over points, for the range searches of vertex merging: cells of side
//! 2r (the search diameter), so that the ball of radius r about any point meets at most the
//! 2 × 2 × 2 cells around it (SmallVCM's layout, and the gather the wavefront will do). Cells
//! hash into a table of as many slots as points (a power of two); a counting sort puts each
//! slot's points in ascending index order, so the order of a search's results is fixed by the
//! points alone.

use glam::Vec3;

/// The grid of one set of points and one search radius.
#[derive(Clone, Debug, Default)]
pub struct HashGrid {
    radius: f32,
    /// Side of a cell: 2 × radius.
    cell: f32,
    /// Slot s holds `items[starts[s] .. starts[s + 1]]`.
    starts: Vec<u32>,
    /// Point indices, sorted by slot, ascending within a slot.
    items: Vec<u32>,
    points: Vec<Vec3>,
}

/// The classic three large primes of the cells' hash (Teschner et al. 2003); the wavefront's
/// grid takes them from the prelude (GRID_PRIME_X, _Y, _Z), so both hash alike.
pub const HASH_PRIMES: [u32; 3] = [73_856_093, 19_349_663, 83_492_791];

/// A cell's integer coordinates hashed into one of `slots` (a power of two) slots, in wrapping
/// u32 arithmetic.
fn slot(c: [i32; 3], slots: usize) -> usize {
    let [px, py, pz] = HASH_PRIMES;
    let h = (c[0] as u32).wrapping_mul(px)
        ^ (c[1] as u32).wrapping_mul(py)
        ^ (c[2] as u32).wrapping_mul(pz);
    h as usize & (slots - 1)
}

impl HashGrid {
    /// The grid of `points` for searches of radius `radius` (> 0).
    pub fn build(points: Vec<Vec3>, radius: f32) -> HashGrid {
        let slots = points.len().max(1).next_power_of_two();
        let cell = 2.0 * radius;
        let mut grid = HashGrid {
            radius,
            cell,
            starts: vec![0; slots + 1],
            items: vec![0; points.len()],
            points,
        };
        let slot_of: Vec<usize> = grid
            .points
            .iter()
            .map(|&p| slot(grid.cell_of(p), slots))
            .collect();
        for &s in &slot_of {
            grid.starts[s + 1] += 1;
        }
        for s in 0..slots {
            grid.starts[s + 1] += grid.starts[s];
        }
        let mut next = grid.starts.clone();
        for (i, &s) in slot_of.iter().enumerate() {
            grid.items[next[s] as usize] = i as u32;
            next[s] += 1;
        }
        grid
    }

    /// The search radius.
    pub fn radius(&self) -> f32 {
        self.radius
    }

    fn cell_of(&self, p: Vec3) -> [i32; 3] {
        let c = (p / self.cell).floor();
        [c.x as i32, c.y as i32, c.z as i32]
    }

    /// Calls `found` with the index of every point within the radius of `q` (|p − q| ≤ r), each
    /// once, slot by slot in a fixed order and ascending within a slot.
    pub fn search(&self, q: Vec3, mut found: impl FnMut(u32)) {
        if self.points.is_empty() {
            return;
        }
        let slots = self.starts.len() - 1;
        // The cells that the ball [q − r, q + r] meets: two per axis (cells are 2r wide).
        let lo = self.cell_of(q - Vec3::splat(self.radius));
        let (mut seen, mut seen_n) = ([usize::MAX; 8], 0);
        let r2 = self.radius * self.radius;
        for n in 0..8 {
            let c = [
                lo[0].wrapping_add(n & 1),
                lo[1].wrapping_add((n >> 1) & 1),
                lo[2].wrapping_add((n >> 2) & 1),
            ];
            let s = slot(c, slots);
            // Two cells that hash to one slot: search it once.
            if seen[..seen_n].contains(&s) {
                continue;
            }
            seen[seen_n] = s;
            seen_n += 1;
            let range = self.starts[s] as usize..self.starts[s + 1] as usize;
            for &i in &self.items[range] {
                if (self.points[i as usize] - q).length_squared() <= r2 {
                    found(i);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::SampleStream;

    #[test]
    fn search_finds_exactly_the_points_within_the_radius_once_each() {
        let rng = SampleStream::new(3, 4, 5);
        let point = |i: u32| {
            let u = rng.get4(i);
            Vec3::new(u[0], u[1], u[2]) * 4.0 - Vec3::splat(2.0)
        };
        let points: Vec<Vec3> = (0..5000).map(point).collect();
        for radius in [0.01f32, 0.1, 0.7] {
            let grid = HashGrid::build(points.clone(), radius);
            for q in 0..300 {
                let q = point(100_000 + q);
                let mut found = Vec::new();
                grid.search(q, |i| found.push(i));
                let mut brute: Vec<u32> = (0..points.len() as u32)
                    .filter(|&i| (points[i as usize] - q).length_squared() <= radius * radius)
                    .collect();
                let mut sorted = found.clone();
                sorted.sort();
                brute.sort();
                assert_eq!(sorted, brute, "radius {radius}");
                // The same search, the same order.
                let mut again = Vec::new();
                grid.search(q, |i| again.push(i));
                assert_eq!(found, again);
            }
        }
    }
}
