//! The SPH-interpolated density on a pixel grid, as splash renders it after a run:
//! rho(x) = sum_j m_j W(|x - x_j|, h_j) (Monaghan 1992, ARA&A 30, 543, eq. 2.4, the interpolant
//! evaluated at the pixel centres, scatter form with each particle's own h). A 2D scene is mapped
//! over its plane; a 3D scene through its cross-section z = 0, with the 3D kernel at the 3D
//! distance (a slice, not a column density).
//!
//! The work is split into bands of rows, each summed by one rayon task from the particles whose
//! support reaches it; [`density_map_direct`] is the plain double loop the tests compare with.

use rayon::prelude::*;

use crate::frame::Frame;
use crate::kernel::{CubicSpline, Kernel, KernelKind, WendlandC2, WendlandC4};

/// Rows summed by one parallel task.
const BAND_ROWS: usize = 8;

/// The smallest smoothing length used for the map, in pixels (dimensionless): a particle smaller
/// than a pixel would fall between the pixel centres (or, at half a pixel, be summed 50% too
/// heavy), so its h is raised to one pixel: its support then spans four pixels across and the
/// sum over pixel centres keeps its mass to a few per cent.
pub const MIN_H_PER_PIXEL: f64 = 1.0;

/// Largest number of pixels along a side (`--map-size` is refused above it).
pub const MAX_PIXELS: usize = 4096;

/// A grid of square pixels over a rectangle of the plane: x to the right, y up; pixel (i, j) has
/// its centre at x = `x_min` + (i + 1/2) `pixel`, y = `y_max` - (j + 1/2) `pixel` (row 0 at the
/// top, the order images are stored in).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grid {
    /// Left edge (length).
    pub x_min: f64,
    /// Top edge (length).
    pub y_max: f64,
    /// Side of a pixel (length).
    pub pixel: f64,
    /// Pixels along x.
    pub width: usize,
    /// Pixels along y.
    pub height: usize,
}

impl Grid {
    /// Square pixels covering `x` × `y` (length) with `pixels` along the longer side (at least one
    /// along the shorter); `None` for an empty or non-finite rectangle or `pixels` outside
    /// 1..=[`MAX_PIXELS`].
    pub fn covering(x: [f64; 2], y: [f64; 2], pixels: usize) -> Option<Grid> {
        let (w, h) = (x[1] - x[0], y[1] - y[0]);
        let long = w.max(h);
        if !(long.is_finite() && long > 0.0 && w >= 0.0 && h >= 0.0 && (1..=MAX_PIXELS).contains(&pixels)) {
            return None;
        }
        let pixel = long / pixels as f64;
        let count = |side: f64| ((side / pixel).round() as usize).clamp(1, pixels);
        Some(Grid { x_min: x[0], y_max: y[1], pixel, width: count(w), height: count(h) })
    }

    /// x of the centre of column `i` (length).
    pub fn x(&self, i: usize) -> f64 {
        self.x_min + (i as f64 + 0.5) * self.pixel
    }

    /// y of the centre of row `j` (length).
    pub fn y(&self, j: usize) -> f64 {
        self.y_max - (j as f64 + 0.5) * self.pixel
    }
}

/// An interpolated density field on a [`Grid`].
#[derive(Clone, Debug, PartialEq)]
pub struct DensityMap {
    /// Where the pixels are.
    pub grid: Grid,
    /// Density at each pixel centre, row by row from the top (mass / length^d: area density in
    /// 2D, volume density in a 3D cross-section); 0 where no particle reaches.
    pub values: Vec<f64>,
}

/// One particle as the map sees it: its position in the plane, its distance from the plane
/// squared, its (raised) h and m sigma_d / h^d.
#[derive(Clone, Copy)]
struct Splat {
    x: f64,
    y: f64,
    dz2: f64,
    h: f64,
    /// Support radius in the plane (length).
    reach: f64,
    /// m_j sigma_d / h_j^d (mass / length^d).
    norm: f64,
}

/// The SPH density of `frame` on `grid` (2D scenes: their plane; 3D: the cross-section z = 0),
/// summed in parallel bands of rows. `None` for a 1D frame or one without densities or h.
pub fn density_map(frame: &Frame, kernel: KernelKind, grid: &Grid) -> Option<DensityMap> {
    match kernel {
        KernelKind::M4 => banded::<CubicSpline>(frame, grid),
        KernelKind::WendlandC2 => banded::<WendlandC2>(frame, grid),
        KernelKind::WendlandC4 => banded::<WendlandC4>(frame, grid),
    }
}

/// [`density_map`] by the plain loop over every pixel and every particle (the reference the
/// tests compare the banded sum with; too slow for large frames).
pub fn density_map_direct(frame: &Frame, kernel: KernelKind, grid: &Grid) -> Option<DensityMap> {
    match kernel {
        KernelKind::M4 => direct::<CubicSpline>(frame, grid),
        KernelKind::WendlandC2 => direct::<WendlandC2>(frame, grid),
        KernelKind::WendlandC4 => direct::<WendlandC4>(frame, grid),
    }
}

fn splats<K: Kernel>(frame: &Frame, grid: &Grid) -> Option<Vec<Splat>> {
    let dim = frame.dim;
    let h = frame.h();
    if !(2..=3).contains(&dim) || h.len() != frame.len() || frame.masses.len() != frame.len() {
        return None;
    }
    let h_min = MIN_H_PER_PIXEL * grid.pixel;
    let mut out = Vec::new();
    for i in 0..frame.len() {
        let p = frame.positions[i];
        let hi = h[i].max(h_min);
        let support = K::SUPPORT * hi;
        let dz2 = if dim == 3 { p[2] * p[2] } else { 0.0 };
        let reach2 = support * support - dz2;
        if !(reach2 > 0.0 && p[0].is_finite() && p[1].is_finite() && frame.masses[i].is_finite()) {
            continue;
        }
        let norm = frame.masses[i] * K::sigma(dim) / hi.powi(dim as i32);
        out.push(Splat { x: p[0], y: p[1], dz2, h: hi, reach: reach2.sqrt(), norm });
    }
    Some(out)
}

/// The contribution of `s` at the pixel centre (x, y).
#[inline]
fn weight<K: Kernel>(s: &Splat, x: f64, y: f64, dim: usize) -> f64 {
    let (dx, dy) = (x - s.x, y - s.y);
    let r2 = dx * dx + dy * dy + s.dz2;
    let q = r2.sqrt() / s.h;
    if q < K::SUPPORT { s.norm * K::f(q, dim) } else { 0.0 }
}

/// Rows (inclusive) and columns (inclusive) of `grid` that `s` may reach; `None` if none.
fn footprint(s: &Splat, grid: &Grid) -> Option<([usize; 2], [usize; 2])> {
    let last_col = grid.width as f64 - 1.0;
    let last_row = grid.height as f64 - 1.0;
    let c0 = ((s.x - s.reach - grid.x_min) / grid.pixel - 0.5).ceil().max(0.0);
    let c1 = ((s.x + s.reach - grid.x_min) / grid.pixel - 0.5).floor().min(last_col);
    let r0 = ((grid.y_max - s.y - s.reach) / grid.pixel - 0.5).ceil().max(0.0);
    let r1 = ((grid.y_max - s.y + s.reach) / grid.pixel - 0.5).floor().min(last_row);
    (c0 <= c1 && r0 <= r1).then_some(([r0 as usize, r1 as usize], [c0 as usize, c1 as usize]))
}

fn banded<K: Kernel>(frame: &Frame, grid: &Grid) -> Option<DensityMap> {
    let dim = frame.dim;
    let splats = splats::<K>(frame, grid)?;
    let bands = grid.height.div_ceil(BAND_ROWS);
    // Which particles reach which band (in particle order, so each pixel sums in particle order
    // like the direct loop, and the result does not depend on the thread count).
    let mut members: Vec<Vec<(u32, [usize; 2])>> = vec![Vec::new(); bands];
    for (k, s) in splats.iter().enumerate() {
        if let Some((rows, cols)) = footprint(s, grid) {
            for band in rows[0] / BAND_ROWS..=rows[1] / BAND_ROWS {
                members[band].push((k as u32, cols));
            }
        }
    }
    let width = grid.width;
    let mut values = vec![0.0; width * grid.height];
    values.par_chunks_mut(BAND_ROWS * width).zip(members.par_iter()).enumerate().for_each(|(band, (out, list))| {
        let j0 = band * BAND_ROWS;
        let rows = out.len() / width;
        for &(k, cols) in list {
            let s = &splats[k as usize];
            for r in 0..rows {
                let y = grid.y(j0 + r);
                if (y - s.y).abs() > s.reach {
                    continue;
                }
                let row = &mut out[r * width..(r + 1) * width];
                for i in cols[0]..=cols[1] {
                    row[i] += weight::<K>(s, grid.x(i), y, dim);
                }
            }
        }
    });
    Some(DensityMap { grid: *grid, values })
}

fn direct<K: Kernel>(frame: &Frame, grid: &Grid) -> Option<DensityMap> {
    let dim = frame.dim;
    let splats = splats::<K>(frame, grid)?;
    let mut values = vec![0.0; grid.width * grid.height];
    for j in 0..grid.height {
        for i in 0..grid.width {
            let (x, y) = (grid.x(i), grid.y(j));
            for s in &splats {
                values[j * grid.width + i] += weight::<K>(s, x, y, dim);
            }
        }
    }
    Some(DensityMap { grid: *grid, values })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::{Column, H};

    /// A square (2D) or cubic (3D) lattice of spacing `dx` filling [-1, 1]^d at density 1, with
    /// h = hfact dx, slightly jittered so that the sums are not symmetric by accident.
    fn lattice(dim: usize, n: usize, hfact: f64) -> Frame {
        let dx = 2.0 / n as f64;
        let mut positions = Vec::new();
        let coord = |k: usize, jitter: f64| -1.0 + (k as f64 + 0.5 + jitter) * dx;
        let nz = if dim == 3 { n } else { 1 };
        for a in 0..n {
            for b in 0..n {
                for c in 0..nz {
                    let jit = 0.05 * (((a * 7 + b * 13 + c * 3) % 11) as f64 / 11.0 - 0.5);
                    let z = if dim == 3 { coord(c, -jit) } else { 0.0 };
                    positions.push([coord(a, jit), coord(b, -jit), z]);
                }
            }
        }
        let count = positions.len();
        let mass = dx.powi(dim as i32);
        Frame {
            dim,
            masses: vec![mass; count],
            columns: vec![Column { field: H, values: vec![hfact * dx; count] }],
            positions,
            ..Default::default()
        }
    }

    #[test]
    fn grid_has_square_pixels_and_centres() {
        let g = Grid::covering([-1.0, 1.0], [0.0, 0.5], 40).expect("grid");
        assert_eq!((g.width, g.height), (40, 10));
        assert!((g.pixel - 0.05).abs() < 1e-15);
        assert!((g.x(0) + 0.975).abs() < 1e-12 && (g.y(0) - 0.475).abs() < 1e-12);
        assert!(Grid::covering([0.0, 0.0], [0.0, 0.0], 10).is_none());
        assert!(Grid::covering([0.0, 1.0], [0.0, 1.0], 0).is_none());
        assert!(Grid::covering([0.0, f64::NAN], [0.0, 1.0], 8).is_none());
    }

    #[test]
    fn uniform_gas_maps_to_its_density_in_2d_and_3d() {
        for (dim, n) in [(2, 60), (3, 24)] {
            let grid = Grid::covering([-0.5, 0.5], [-0.5, 0.5], 32).expect("grid");
            for kernel in [KernelKind::M4, KernelKind::WendlandC2, KernelKind::WendlandC4] {
                let frame = lattice(dim, n, kernel.default_hfact());
                let map = density_map(&frame, kernel, &grid).expect("map");
                let worst = map.values.iter().map(|v| (v - 1.0).abs()).fold(0.0, f64::max);
                assert!(worst < 0.03, "{dim}D {kernel:?}: |rho - 1| up to {worst}");
            }
        }
    }

    #[test]
    fn banded_sum_equals_the_direct_loop_bit_for_bit() {
        for dim in [2, 3] {
            let frame = lattice(dim, if dim == 2 { 30 } else { 12 }, 1.2);
            // A grid larger than the cloud, with a height that is not a multiple of the band.
            let grid = Grid::covering([-1.3, 1.4], [-1.2, 1.4], 45).expect("grid");
            let banded = density_map(&frame, KernelKind::M4, &grid).expect("map");
            let direct = density_map_direct(&frame, KernelKind::M4, &grid).expect("map");
            assert_eq!(banded, direct, "{dim}D");
            // Outside the cloud's support the map is empty.
            assert_eq!(banded.values[0], 0.0);
        }
    }

    #[test]
    fn tiny_particles_do_not_fall_between_pixels() {
        // One particle of mass 1 with h far below a pixel: its mass is still on the map.
        let frame = Frame {
            dim: 2,
            positions: vec![[0.013, -0.021, 0.0]],
            masses: vec![1.0],
            columns: vec![Column { field: H, values: vec![1e-6] }],
            ..Default::default()
        };
        let grid = Grid::covering([-1.0, 1.0], [-1.0, 1.0], 64).expect("grid");
        let map = density_map(&frame, KernelKind::M4, &grid).expect("map");
        let mass: f64 = map.values.iter().sum::<f64>() * grid.pixel * grid.pixel;
        assert!((mass - 1.0).abs() < 0.1, "mass on the map {mass}");
    }

    #[test]
    fn one_dimension_has_no_map() {
        let frame = Frame { dim: 1, ..Default::default() };
        let grid = Grid::covering([0.0, 1.0], [0.0, 1.0], 8).expect("grid");
        assert!(density_map(&frame, KernelKind::M4, &grid).is_none());
    }
}
