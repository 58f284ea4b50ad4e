//! A linked-cell grid for the neighbour-list build, with a per-particle search
//! range so that wide size distributions stay cheap.
//!
//! Each pair is found once, by its larger particle (ties broken by index):
//! particle i only looks for partners j with (r_j, j) < (r_i, i), so its search
//! range is 2 r_i + skin. Small particles scan a few small cells; the few
//! large ones sweep a wider block. The cell size is chosen by a cost model.

use crate::Vec3;

/// Relative margin on the cell reach that absorbs rounding in the cell index.
const REACH_MARGIN: f64 = 1e-9;
/// At most this many cells per particle (bounds the grid's memory).
const MAX_CELLS_PER_PARTICLE: f64 = 8.0;

/// Particles binned into cells covering `[lower, lower + extent)`.
pub(crate) struct Grid {
    lower: Vec3,
    cell: Vec3,
    n: [usize; 3],
    periodic: bool,
    /// `start[c]..start[c + 1]` indexes `items` for cell c.
    start: Vec<u32>,
    /// Particle indices, grouped by cell, increasing within a cell.
    items: Vec<u32>,
}

impl Grid {
    /// Bins `positions` (inside the region) into cells of at least `cell_min`.
    pub(crate) fn build(
        positions: &[Vec3],
        lower: Vec3,
        extent: Vec3,
        cell_min: f64,
        periodic: bool,
    ) -> Self {
        let mut n = [1usize; 3];
        let mut cell = extent;
        for a in 0..3 {
            n[a] = ((extent[a] / cell_min).floor() as usize).max(1);
            cell[a] = extent[a] / n[a] as f64;
        }
        let mut grid = Grid {
            lower,
            cell,
            n,
            periodic,
            start: vec![0; n[0] * n[1] * n[2] + 1],
            items: vec![0; positions.len()],
        };
        let cells: Vec<usize> = positions
            .iter()
            .map(|x| grid.linear(grid.cell_of(x)))
            .collect();
        for &c in &cells {
            grid.start[c + 1] += 1;
        }
        for c in 0..grid.start.len() - 1 {
            grid.start[c + 1] += grid.start[c];
        }
        let mut fill = grid.start.clone();
        for (i, &c) in cells.iter().enumerate() {
            grid.items[fill[c] as usize] = i as u32;
            fill[c] += 1;
        }
        grid
    }

    /// Calls `visit(j)` for every particle j in the cells within `reach` of `x`
    /// (each cell once, also when the reach wraps around a small periodic box).
    #[inline]
    pub(crate) fn for_each_near(&self, x: &Vec3, reach: f64, mut visit: impl FnMut(usize)) {
        let home = self.cell_of(x);
        let mut ranges = [(0isize, 0isize); 3];
        for a in 0..3 {
            let k = (reach / self.cell[a] * (1.0 + REACH_MARGIN) + REACH_MARGIN).ceil() as isize;
            let (h, n) = (home[a] as isize, self.n[a] as isize);
            ranges[a] = if self.periodic && 2 * k + 1 >= n {
                (0, n - 1)
            } else if self.periodic {
                (h - k, h + k)
            } else {
                ((h - k).max(0), (h + k).min(n - 1))
            };
        }
        for cz in ranges[2].0..=ranges[2].1 {
            for cy in ranges[1].0..=ranges[1].1 {
                for cx in ranges[0].0..=ranges[0].1 {
                    let c = self.linear([self.wrap(cx, 0), self.wrap(cy, 1), self.wrap(cz, 2)]);
                    for &j in &self.items[self.start[c] as usize..self.start[c + 1] as usize] {
                        visit(j as usize);
                    }
                }
            }
        }
    }

    fn wrap(&self, c: isize, axis: usize) -> usize {
        c.rem_euclid(self.n[axis] as isize) as usize
    }

    fn cell_of(&self, x: &Vec3) -> [usize; 3] {
        let mut c = [0usize; 3];
        for a in 0..3 {
            let u = ((x[a] - self.lower[a]) / self.cell[a]).floor();
            c[a] = (u.max(0.0) as usize).min(self.n[a] - 1);
        }
        c
    }

    fn linear(&self, c: [usize; 3]) -> usize {
        (c[2] * self.n[1] + c[1]) * self.n[0] + c[0]
    }
}

/// The cell size that minimises the estimated build cost: cells visited plus
/// candidates tested, summed over particles with per-particle reach 2 r + skin.
pub(crate) fn choose_cell_size(radius: &[f64], skin: f64, extent: Vec3) -> f64 {
    let volume = extent.x * extent.y * extent.z;
    let density = radius.len() as f64 / volume;
    let mut sorted = radius.to_vec();
    sorted.sort_by(f64::total_cmp);
    let quantile = |q: f64| sorted[((sorted.len() - 1) as f64 * q).round() as usize];
    let smallest_allowed = (volume / (MAX_CELLS_PER_PARTICLE * radius.len() as f64)).cbrt();
    let cost = |c: f64| -> f64 {
        radius
            .iter()
            .map(|r| {
                let k = ((2.0 * r + skin) / c).ceil();
                let cells = (2.0 * k + 1.0).powi(3);
                cells * (1.0 + density * c * c * c)
            })
            .sum()
    };
    [0.0, 0.25, 0.5, 0.75, 1.0]
        .iter()
        .map(|&q| ((2.0 * quantile(q) + skin) * (1.0 + 1e-6)).max(smallest_allowed))
        .min_by(|&a, &b| cost(a).total_cmp(&cost(b)))
        .unwrap_or(smallest_allowed)
}
