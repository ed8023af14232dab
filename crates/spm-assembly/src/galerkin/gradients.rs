//! The smoothed gradients g_sI of the sub-cells (crate::galerkin::strains), streamed one
//! layer of sub-cells (fixed z index) at a time ([`LayerStream`]), each sub-cell face point
//! evaluated once and shared by the two sub-cells it bounds (half of the evaluations of six
//! per sub-cell), the same sums in the same order, so the same bits.

use super::cells::Cells;
use super::shape::{shape_error, MomentError, ShapeFunctions};
use super::strains::Value;
use crate::discretization::AssemblyError;
use rayon::prelude::*;
use spm_core::{Par, Vec3};

/// Face points per parallel task.
const POINTS_PER_TASK: usize = 64;

/// The smoothed gradients of one layer of sub-cells (fixed z index `t`): row k (sub-cell
/// `s0 + k` of the lattice order of the sub-cell grid, x fastest) holds g_sI for the
/// particles I whose support reaches a face point of s, particles increasing; with the
/// sub-cell volumes.
pub(super) struct Layer<G> {
    pub s0: usize,
    pub ptr: Vec<usize>,
    pub cols: Vec<u32>,
    pub values: Vec<G>,
    pub volume: Vec<f64>,
}

impl<G> Layer<G> {
    /// Sub-cells in the layer.
    pub fn len(&self) -> usize {
        self.volume.len()
    }
}

/// The shape-function values at a list of points: point q's (particle, ψ) in
/// `entries[start[q]..start[q + 1]]`, particles increasing.
struct PointValues<T> {
    start: Vec<usize>,
    entries: Vec<(u32, T)>,
}

impl<T: Copy> PointValues<T> {
    fn of(&self, q: usize) -> &[(u32, T)] {
        &self.entries[self.start[q]..self.start[q + 1]]
    }
}

/// One chunk of points' values: the length of each point's list, the lists one after the
/// other.
type Chunk<T> = (Vec<usize>, Vec<(u32, T)>);

/// Evaluates the shape functions at `points`, in parallel chunks, in order.
fn eval_points<V: Value>(
    sf: &ShapeFunctions,
    points: &[Vec3],
    par: Par,
) -> Result<PointValues<V>, MomentError> {
    let chunk = |pts: &[Vec3]| -> Result<Chunk<V>, MomentError> {
        let (mut lens, mut entries, mut buf) =
            (Vec::with_capacity(pts.len()), Vec::new(), Vec::new());
        for x in pts {
            V::eval(sf, x, &mut buf)?;
            lens.push(buf.len());
            entries.extend_from_slice(&buf);
        }
        Ok((lens, entries))
    };
    let parts: Vec<_> = match par {
        Par::Seq => points.chunks(POINTS_PER_TASK).map(chunk).collect(),
        Par::Rayon => points.par_chunks(POINTS_PER_TASK).map(chunk).collect(),
    };
    let mut start = Vec::with_capacity(points.len() + 1);
    start.push(0);
    let mut entries = Vec::new();
    for part in parts {
        let (lens, e) = part?;
        for l in lens {
            start.push(start.last().copied().unwrap_or(0) + l);
        }
        entries.extend(e);
    }
    Ok(PointValues { start, entries })
}

/// Per axis, the sub-cell edges and centres ((lo + hi) / 2, as a sub-cell's centre is).
struct Grid {
    dims: [usize; 3],
    edge: [Vec<f64>; 3],
    centre: [Vec<f64>; 3],
}

impl Grid {
    fn of(cells: &Cells) -> Self {
        let edge = cells.sub_edges.clone();
        let centre = [0, 1, 2].map(|k| edge[k].windows(2).map(|w| (w[0] + w[1]) * 0.5).collect());
        Self {
            dims: cells.subcell_dims(),
            edge,
            centre,
        }
    }

    /// The face points of layer `tz` normal to x ((mx + 1) × my, x fastest) and to y
    /// (mx × (my + 1)), and the z faces on the layer's top edge (mx × my).
    fn layer_points(&self, tz: usize) -> Vec<Vec3> {
        let [mx, my, _] = self.dims;
        let (e, c) = (&self.edge, &self.centre);
        let mut pts = Vec::with_capacity((mx + 1) * my + mx * (my + 1) + mx * my);
        for iy in 0..my {
            for fx in 0..=mx {
                pts.push(Vec3::new(e[0][fx], c[1][iy], c[2][tz]));
            }
        }
        for fy in 0..=my {
            for ix in 0..mx {
                pts.push(Vec3::new(c[0][ix], e[1][fy], c[2][tz]));
            }
        }
        pts.extend(self.z_points(tz + 1));
        pts
    }

    /// The z face points on sub-cell edge `fz` (mx × my, x fastest).
    fn z_points(&self, fz: usize) -> Vec<Vec3> {
        let [mx, my, _] = self.dims;
        let (e, c) = (&self.edge, &self.centre);
        (0..my)
            .flat_map(|iy| (0..mx).map(move |ix| Vec3::new(c[0][ix], c[1][iy], e[2][fz])))
            .collect()
    }
}

/// One line of sub-cells (fixed y and z): the length of each sub-cell's row, the rows'
/// (particle, g) entries one after the other, and the sub-cell volumes.
type Line<G> = (Vec<usize>, Vec<(u32, G)>, Vec<f64>);

/// The sub-cell layers in increasing z, each computed from its face points (the bottom
/// faces are the previous layer's top faces).
pub(super) struct LayerStream<'a, V: Value> {
    grid: Grid,
    sf: &'a ShapeFunctions<'a>,
    par: Par,
    /// The next layer, and the values on its bottom faces once evaluated.
    next: usize,
    bottom: Option<PointValues<V>>,
}

impl<'a, V: Value> LayerStream<'a, V> {
    pub fn new(cells: &Cells, sf: &'a ShapeFunctions<'a>, par: Par) -> Self {
        Self {
            grid: Grid::of(cells),
            sf,
            par,
            next: 0,
            bottom: None,
        }
    }

    /// Layers in all.
    pub fn layers(&self) -> usize {
        self.grid.dims[2]
    }

    /// The z of sub-cell edge `t` (layer t lies between edges t and t + 1).
    pub fn edge(&self, t: usize) -> f64 {
        self.grid.edge[2][t]
    }

    /// The index of the next layer [`Self::next_layer`] computes.
    pub fn next_index(&self) -> usize {
        self.next
    }

    /// The next layer's gradients.
    pub fn next_layer(&mut self) -> Result<Layer<V::Grad>, MomentError> {
        let (grid, tz) = (&self.grid, self.next);
        let [mx, my, _] = grid.dims;
        let bottom = match self.bottom.take() {
            Some(b) => b,
            None => eval_points::<V>(self.sf, &grid.z_points(tz), self.par)?,
        };
        let faces = eval_points::<V>(self.sf, &grid.layer_points(tz), self.par)?;
        let (y0, z0) = ((mx + 1) * my, (mx + 1) * my + mx * (my + 1));
        // The six faces of sub-cell (ix, iy): (values, axis, side) in the order of the sums.
        let six = |ix: usize, iy: usize| {
            let (x, y, z) = (ix + (mx + 1) * iy, y0 + ix + mx * iy, ix + mx * iy);
            [
                (faces.of(x), 0, -1.0),
                (faces.of(x + 1), 0, 1.0),
                (faces.of(y), 1, -1.0),
                (faces.of(y + mx), 1, 1.0),
                (bottom.of(z), 2, -1.0),
                (faces.of(z0 + z), 2, 1.0),
            ]
        };
        let line = |acc: &mut Vec<(u32, V::Grad)>, iy: usize| -> Line<V::Grad> {
            let (mut lens, mut entries) = (Vec::with_capacity(mx), Vec::new());
            let mut vols = Vec::with_capacity(mx);
            for ix in 0..mx {
                let (idx, e) = ([ix, iy, tz], &grid.edge);
                let lo = Vec3::from_fn(|k, _| e[k][idx[k]]);
                let hi = Vec3::from_fn(|k, _| e[k][idx[k] + 1]);
                let size = hi - lo;
                let vol = size[0] * size[1] * size[2];
                acc.clear();
                for (list, axis, side) in six(ix, iy) {
                    let area = vol / size[axis];
                    acc.extend(
                        list.iter()
                            .map(|&(i, psi)| (i, psi.face(axis, side * area))),
                    );
                }
                merge_scaled::<V>(acc, 1.0 / vol);
                lens.push(acc.len());
                entries.extend_from_slice(acc);
                vols.push(vol);
            }
            (lens, entries, vols)
        };
        let lines: Vec<Line<V::Grad>> = match self.par {
            Par::Seq => (0..my).map(|iy| line(&mut Vec::new(), iy)).collect(),
            Par::Rayon => (0..my).into_par_iter().map_init(Vec::new, line).collect(),
        };
        let total = lines.iter().map(|l| l.1.len()).sum();
        let mut layer = Layer {
            s0: tz * mx * my,
            ptr: Vec::with_capacity(mx * my + 1),
            cols: Vec::with_capacity(total),
            values: Vec::with_capacity(total),
            volume: Vec::with_capacity(mx * my),
        };
        layer.ptr.push(0);
        for (lens, entries, vols) in lines {
            for l in lens {
                layer.ptr.push(layer.ptr[layer.ptr.len() - 1] + l);
            }
            layer.cols.extend(entries.iter().map(|e| e.0));
            layer.values.extend(entries.iter().map(|e| e.1));
            layer.volume.extend(vols);
        }
        // The top faces of this layer are the bottom faces of the next.
        self.bottom = Some(PointValues {
            start: faces.start[z0..]
                .iter()
                .map(|&q| q - faces.start[z0])
                .collect(),
            entries: faces.entries[faces.start[z0]..].to_vec(),
        });
        self.next += 1;
        Ok(layer)
    }
}

/// Sorts one sub-cell's face terms by particle (stably: the face order within a particle,
/// a fixed summation order), sums each particle's terms and scales the sums by `inv` (1/V_s),
/// in place.
fn merge_scaled<V: Value>(acc: &mut Vec<(u32, V::Grad)>, inv: f64) {
    acc.sort_by_key(|e| e.0);
    let mut len = 0usize;
    for k in 0..acc.len() {
        let (i, g) = acc[k];
        if len > 0 && acc[len - 1].0 == i {
            V::add(&mut acc[len - 1].1, &g);
        } else {
            acc[len] = (i, g);
            len += 1;
        }
    }
    acc.truncate(len);
    for o in acc.iter_mut() {
        V::scale(&mut o.1, inv);
    }
}

/// The moment error to report when a face point's moment matrix fails: the first failing
/// sub-cell's (sub-cells in order, each's faces in the order of the sums), found by
/// evaluating sub-cell by sub-cell.
pub(super) fn first_moment_error<V: Value>(
    cells: &Cells,
    sf: &ShapeFunctions,
    h_over_dx: f64,
    found: MomentError,
) -> AssemblyError {
    let [mx, my, mz] = cells.subcell_dims();
    let e = &cells.sub_edges;
    let mut buf: Vec<(u32, V)> = Vec::new();
    for s in 0..mx * my * mz {
        let idx = [s % mx, (s / mx) % my, s / (mx * my)];
        let lo = Vec3::from_fn(|k, _| e[k][idx[k]]);
        let hi = Vec3::from_fn(|k, _| e[k][idx[k] + 1]);
        let centre = (lo + hi) * 0.5;
        for axis in 0..3 {
            for x_face in [lo[axis], hi[axis]] {
                let mut x = centre;
                x[axis] = x_face;
                if let Err(m) = V::eval(sf, &x, &mut buf) {
                    return shape_error(h_over_dx, m);
                }
            }
        }
    }
    shape_error(h_over_dx, found)
}
