//! K = Σ_s V_s B_sᵀ C B_s and the system operator L = −R V⁻¹ K (crate::galerkin::strains),
//! streamed into L's final arrays.
//!
//! Row a of R L needs the rows of K of a and of its face neighbours (R couples face
//! neighbours only), so K is computed one lattice plane (fixed z) at a time and kept for
//! three planes: the rows of L of plane z are written, in place, once K is known on planes
//! z − 1, z, z + 1. The pattern comes first — K's (from the sub-cells that hold each
//! particle) and the length of every row of L (the union over R's row) — so that L is
//! allocated once at its final size. The sub-cell gradients are streamed in layers for both
//! passes (crate::galerkin::window), so only a few layers of them are ever held. Every block is the same sum in the same order as row
//! lists merged by column would give (K: sub-cells increasing, then their particles; R L:
//! L's row a, then R's columns increasing), so the same bits for any thread count.

use super::gradients::LayerStream;
use super::mass::Reciprocal;
use super::shape::MomentError;
use super::strains::{SubcellLame, Value};
use super::window::{LayerWindow, PlaneHolders};
use rayon::prelude::*;
use spm_core::sparse::{fill_rows, fill_slices, row_ptr_of};
use spm_core::{
    BlockCsr, BlockValue, CsrValue, Mat3, Par, StencilBlockCsr, StencilBuilder, StepMatrix,
    STENCIL_TOLERANCE,
};
use spm_scene::Particles;
use std::collections::VecDeque;
use std::ops::Range;

/// How row a of R V⁻¹ K becomes row a of L: the factor s_a of K's row (−1/V_a, or
/// −1/(ρ_a^{1/2} V_a) in a varying density), R (γ > 0), the final 1/ρ_a^{1/2}, and the
/// components a particle on a mirror plane lacks.
pub(super) struct SystemRows<'a> {
    pub scale: Vec<f64>,
    pub reciprocal: Option<Reciprocal>,
    pub sqrt_rho: Option<Vec<f64>>,
    /// Per particle, the kept components (1 or 0), with mirror faces.
    pub keep: Option<Vec<[f64; 3]>>,
    pub particles: &'a Particles,
}

/// The columns a row can reach: particles within `reach` lattice steps per axis of the
/// row's particle, so within `base` of it in lattice order. Column j of row a has the slot
/// j − a + base (distinct columns, distinct slots), found without a division.
#[derive(Clone, Copy)]
struct Offsets {
    base: usize,
}

impl Offsets {
    fn new(p: &Particles, reach: [usize; 3]) -> Self {
        let [nx, ny, _] = p.dims;
        Self {
            base: reach[0] + nx * (reach[1] + ny * reach[2]),
        }
    }
    fn len(&self) -> usize {
        2 * self.base + 1
    }
    #[inline]
    fn slot(&self, a: usize, j: usize) -> usize {
        j + self.base - a
    }
}

/// A pattern: row pointers and increasing columns.
struct Pattern {
    ptr: Vec<usize>,
    cols: Vec<u32>,
}

impl Pattern {
    fn row(&self, a: usize) -> &[u32] {
        &self.cols[self.ptr[a]..self.ptr[a + 1]]
    }
}

/// Per-thread scratch of a row: a value and a mark per slot, and the columns touched.
struct Scratch {
    acc: Vec<Mat3>,
    mark: Vec<bool>,
    touched: Vec<u32>,
}

impl Scratch {
    fn new(slots: usize) -> Self {
        Self {
            acc: vec![Mat3::zeros(); slots],
            mark: vec![false; slots],
            touched: Vec::new(),
        }
    }
}

/// One [`Scratch`] per worker thread, allocated once: a rayon task takes its thread's (the
/// slot arrays span the lattice offsets a row can reach, megabytes at 63³, so allocating
/// and zeroing them per task would cost more than the rows).
struct Pool(Vec<std::sync::Mutex<Scratch>>);

impl Pool {
    fn with(one: impl Fn() -> Scratch) -> Self {
        let threads = rayon::current_num_threads().max(1);
        Self((0..threads).map(|_| std::sync::Mutex::new(one())).collect())
    }

    fn new(slots: usize) -> Self {
        Self::with(|| Scratch::new(slots))
    }

    /// A pool whose scratches hold only a position per slot (in `touched`).
    fn positions(slots: usize) -> Self {
        Self::with(|| Scratch {
            acc: Vec::new(),
            mark: Vec::new(),
            touched: vec![0; slots],
        })
    }

    /// The calling thread's scratch (every array as it was left: marks cleared).
    fn get(&self) -> std::sync::MutexGuard<'_, Scratch> {
        let k = rayon::current_thread_index().unwrap_or(0) % self.0.len();
        self.0[k].lock().unwrap_or_else(|e| e.into_inner())
    }
}

/// K's pattern: row a holds the particles of the sub-cells that hold a, increasing; plane
/// by plane over the streamed layers of `stream`.
fn stiffness_pattern<V: Value>(
    p: &Particles,
    mut window: LayerWindow<V>,
    cube: Offsets,
    par: Par,
) -> Result<Pattern, MomentError> {
    let plane = p.dims[0] * p.dims[1];
    let mut ptr = Vec::with_capacity(p.len() + 1);
    ptr.push(0usize);
    let mut cols = Vec::new();
    let pool = Pool::new(cube.len());
    for z in 0..p.dims[2] {
        window.cover(z)?;
        let holders = window.holders(z);
        let w = &window;
        let count = |sc: &mut Scratch, a: usize| -> Vec<u32> {
            for &h in holders.row(a) {
                let layer = w.layer(h.layer);
                let sub = h.sub as usize;
                for &j in &layer.cols[layer.ptr[sub]..layer.ptr[sub + 1]] {
                    let k = cube.slot(a, j as usize);
                    if !sc.mark[k] {
                        sc.mark[k] = true;
                        sc.touched.push(j);
                    }
                }
            }
            sc.touched.sort_unstable();
            for &j in &sc.touched {
                sc.mark[cube.slot(a, j as usize)] = false;
            }
            std::mem::take(&mut sc.touched)
        };
        let rows = z * plane..(z + 1) * plane;
        let one = |a: usize| count(&mut pool.get(), a);
        let lists: Vec<Vec<u32>> = match par {
            Par::Seq => rows.map(one).collect(),
            Par::Rayon => rows.into_par_iter().map(one).collect(),
        };
        for l in lists {
            cols.extend_from_slice(&l);
            ptr.push(cols.len());
        }
    }
    Ok(Pattern { ptr, cols })
}

/// The columns of row a of R L (K's row a and those of R's row, merged; K's row a without
/// γ or on a particle that keeps its lumped mass), increasing, into `sc.touched`.
fn system_columns(
    kp: &Pattern,
    recip: Option<&Reciprocal>,
    cube: Offsets,
    sc: &mut Scratch,
    a: usize,
) {
    sc.touched.clear();
    let r = recip.map_or(&[][..], |r| r.row(a));
    if r.is_empty() {
        sc.touched.extend_from_slice(kp.row(a));
        return;
    }
    for b in std::iter::once(a as u32).chain(r.iter().map(|e| e.0)) {
        for &j in kp.row(b as usize) {
            let k = cube.slot(a, j as usize);
            if !sc.mark[k] {
                sc.mark[k] = true;
                sc.touched.push(j);
            }
        }
    }
    sc.touched.sort_unstable();
    for &j in &sc.touched {
        sc.mark[cube.slot(a, j as usize)] = false;
    }
}

/// K's rows of the lattice planes in use, each plane's blocks in K's pattern order.
struct Window {
    plane_rows: usize,
    planes: VecDeque<(usize, Vec<Mat3>)>,
}

impl Window {
    /// Row `b` of K: its blocks, in the order of its columns in `kp`.
    fn row<'w>(&'w self, kp: &Pattern, b: usize) -> &'w [Mat3] {
        let z = b / self.plane_rows;
        let (_, v) = self
            .planes
            .iter()
            .find(|(q, _)| *q == z)
            .expect("K row outside the window");
        let base = kp.ptr[z * self.plane_rows];
        &v[kp.ptr[b] - base..kp.ptr[b + 1] - base]
    }
}

/// What the rows of K are computed from: λ and μ per sub-cell, K's pattern and the slots of
/// its columns.
struct StiffnessRows<'a> {
    lame: &'a SubcellLame,
    kp: Pattern,
    cube: Offsets,
    plane: usize,
    /// Per thread, the position in its row of each slot (in `touched`, one per slot).
    pos: Pool,
}

impl StiffnessRows<'_> {
    /// The blocks of K on lattice plane `z` (the window covering it, `holders` its
    /// particles'), in K's pattern order: row a sums, over the sub-cells s that hold a
    /// (increasing s) and the particles j of each, the block of (g_sa, g_sj). `out` is a
    /// buffer to reuse (a dropped plane's).
    fn plane<V: Value>(
        &self,
        w: &LayerWindow<V>,
        holders: &PlaneHolders,
        z: usize,
        mut out: Vec<Mat3>,
        par: Par,
    ) -> Vec<Mat3> {
        let (kp, cube) = (&self.kp, self.cube);
        let rows = z * self.plane..(z + 1) * self.plane;
        out.clear();
        out.resize(kp.ptr[rows.end] - kp.ptr[rows.start], Mat3::zeros());
        let write = |_: &mut (), a: usize, blocks: &mut [Mat3]| {
            let mut guard = self.pos.get();
            let pos = &mut guard.touched;
            for (k, &j) in kp.row(a).iter().enumerate() {
                pos[cube.slot(a, j as usize)] = k as u32;
            }
            for &h in holders.row(a) {
                let layer = w.layer(h.layer);
                let sub = h.sub as usize;
                let ga = &layer.values[h.entry as usize];
                let v = layer.volume[sub];
                let (lambda, mu) = self.lame.of(w.subcell(h));
                for f in layer.ptr[sub]..layer.ptr[sub + 1] {
                    let k = pos[cube.slot(a, layer.cols[f] as usize)] as usize;
                    blocks[k] += V::block(ga, &layer.values[f], lambda, mu, v);
                }
            }
        };
        fill_slices(&kp.ptr, rows, &mut out, par, || (), write);
        out
    }
}

/// The rows of L of one plane: how they are formed, K's pattern, K on the planes around,
/// and the slots of L's columns.
struct SystemPlane<'a> {
    rows: &'a SystemRows<'a>,
    kp: &'a Pattern,
    w: &'a Window,
    cube: Offsets,
}

impl SystemPlane<'_> {
    /// The values of row `a` of L (its columns `cols` already written) into their final
    /// slice: R L from K's rows, then 1/ρ^{1/2} and the mirror mask.
    fn write(&self, sc: &mut Scratch, a: usize, cols: &[u32], values: &mut [[f64; 9]]) {
        let (rows, kp, w, cube) = (self.rows, self.kp, self.w, self.cube);
        let r = rows.reciprocal.as_ref().map_or(&[][..], |r| r.row(a));
        if r.is_empty() {
            for (v, m) in values.iter_mut().zip(w.row(kp, a)) {
                *v = finish(rows, a, m * rows.scale[a]);
            }
            return;
        }
        for &j in cols.iter() {
            sc.acc[cube.slot(a, j as usize)] = Mat3::zeros();
        }
        for (&j, m) in kp.row(a).iter().zip(w.row(kp, a)) {
            sc.acc[cube.slot(a, j as usize)] += m * rows.scale[a];
        }
        for &(b, wb) in r {
            let b = b as usize;
            for (&j, m) in kp.row(b).iter().zip(w.row(kp, b)) {
                sc.acc[cube.slot(a, j as usize)] += (m * rows.scale[b]) * wb;
            }
        }
        for (v, &j) in values.iter_mut().zip(cols.iter()) {
            *v = finish(rows, a, sc.acc[cube.slot(a, j as usize)]);
        }
    }
}

/// A block of row a of R V⁻¹ K as L stores it: over ρ_a^{1/2} in a varying density, without
/// the components a particle on a mirror plane lacks.
#[inline]
fn finish(rows: &SystemRows, a: usize, mut m: Mat3) -> [f64; 9] {
    if let Some(q) = &rows.sqrt_rho {
        m /= q[a];
    }
    if let Some(keep) = &rows.keep {
        for c in 0..3 {
            for d in 0..3 {
                m[(c, d)] *= keep[a][c];
            }
        }
    }
    <[f64; 9] as CsrValue>::from_entry(m)
}

/// Where the sub-cell gradients come from: a fresh stream of layers for each pass, the
/// support radius, and a bound on the lattice offset (per axis) between two particles of
/// one sub-cell.
pub(super) struct Gradients<'a, V: Value> {
    pub stream: &'a dyn Fn() -> LayerStream<'a, V>,
    pub r: f64,
    pub reach: [usize; 3],
}

/// Where the streamed assembly of L writes it: its blocks, or straight into the stencil
/// storage (rows fed plane by plane to a [`StencilBuilder`]; L is then never held as blocks).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum SystemTarget {
    #[default]
    Blocks,
    /// [`spm_core::Storage::Stencil`] with `f32` or `f64` values, at [`STENCIL_TOLERANCE`].
    Stencil { f32: bool },
}

/// L as the streamed assembly wrote it.
pub enum SystemOut {
    Blocks(BlockCsr),
    Stepping(StepMatrix),
}

/// Writes the rows of one lattice plane: `write(scratch, a, cols, values)` as [`fill_rows`]
/// takes it.
type RowWriter<'a> = dyn Fn(&mut (), usize, &mut [u32], &mut [[f64; 9]]) + Sync + Send + 'a;

/// K (when `keep_stiffness`; else the empty matrix) and L, streamed as the module says, L
/// into `target`.
pub(super) fn stiffness_and_system<V: Value>(
    g: &Gradients<V>,
    lame: &SubcellLame,
    rows: &SystemRows,
    keep_stiffness: bool,
    target: SystemTarget,
    par: Par,
) -> Result<(BlockCsr, SystemOut), MomentError> {
    let p = rows.particles;
    let n = p.len();
    let k_cube = Offsets::new(p, g.reach);
    let window = || LayerWindow::new(p, (g.stream)(), g.r);
    let k = StiffnessRows {
        lame,
        kp: stiffness_pattern(p, window(), k_cube, par)?,
        cube: k_cube,
        plane: p.dims[0] * p.dims[1],
        pos: Pool::positions(k_cube.len()),
    };
    // R couples face neighbours: one more step per axis.
    let l_cube = Offsets::new(p, g.reach.map(|r| r + 1));
    let l_pool = Pool::new(l_cube.len());
    let recip = rows.reciprocal.as_ref();
    let mut planes = Planes {
        k: &k,
        rows,
        l_cube,
        l_pool: &l_pool,
        layers: window(),
        keep_stiffness,
        kept: Vec::new(),
        par,
    };
    let (system, w) = match target {
        SystemTarget::Blocks => {
            let (l_ptr, l_cols) = system_pattern(&k.kp, recip, l_cube, &l_pool, 0..n, par);
            let mut out = None;
            let l = BlockCsr::from_pattern_filled(n, l_ptr, l_cols, [0.0; 9], |t| {
                out = Some(planes.write(&mut |r, write| fill_rows(t, r, par, || (), write)));
            });
            (SystemOut::Blocks(l), out.expect("the fill ran"))
        }
        SystemTarget::Stencil { f32 } => {
            let pattern = |r: Range<usize>| system_pattern(&k.kp, recip, l_cube, &l_pool, r, par);
            if f32 {
                let (m, w) = into_stencil::<f32, V>(&mut planes, &pattern, n, par);
                (SystemOut::Stepping(StepMatrix::Stencil32(m)), w)
            } else {
                let (m, w) = into_stencil::<f64, V>(&mut planes, &pattern, n, par);
                (SystemOut::Stepping(StepMatrix::Stencil64(m)), w)
            }
        }
    };
    let w = w?;
    let stiffness = if keep_stiffness {
        let mut kept = planes.kept;
        kept.extend(w.planes.into_iter().map(|(_, b)| b));
        let values = kept
            .into_iter()
            .flatten()
            .map(<[f64; 9] as CsrValue>::from_entry)
            .collect();
        let Pattern { ptr, cols } = k.kp;
        BlockCsr::try_from_parts(n, n, ptr, cols, values).expect("K: a valid pattern")
    } else {
        BlockCsr::empty(n)
    };
    Ok((stiffness, system))
}

/// Each plane's rows of L, pattern (`pattern` of the plane's rows) and values, made and
/// handed to a stencil builder: the storage, and the window of K's last planes.
fn into_stencil<T: BlockValue, V: Value>(
    planes: &mut Planes<'_, V>,
    pattern: &dyn Fn(Range<usize>) -> (Vec<usize>, Vec<u32>),
    n: usize,
    par: Par,
) -> (StencilBlockCsr<T>, Result<Window, MomentError>) {
    let mut b = StencilBuilder::<T>::new(n, n, STENCIL_TOLERANCE);
    let w = planes
        .write(&mut |r, write| b.push(&chunk(pattern(r.clone()), n, r.start, par, write), par));
    (b.finish(), w)
}

/// The rows `first..` of L with pattern `(ptr, cols)` (global columns) as a matrix of their
/// own, written by `write`.
fn chunk(
    (ptr, cols): (Vec<usize>, Vec<u32>),
    n: usize,
    first: usize,
    par: Par,
    write: &RowWriter,
) -> BlockCsr {
    let rows = ptr.len() - 1;
    BlockCsr::from_pattern_filled(n, ptr, cols, [0.0; 9], |t| {
        fill_rows(
            t,
            0..rows,
            par,
            || (),
            |sc, a, c, v| write(sc, first + a, c, v),
        )
    })
}

/// L's pattern on rows `rows`: row a's columns ([`system_columns`]), pointers from 0.
fn system_pattern(
    kp: &Pattern,
    recip: Option<&Reciprocal>,
    l_cube: Offsets,
    l_pool: &Pool,
    rows: Range<usize>,
    par: Par,
) -> (Vec<usize>, Vec<u32>) {
    let columns = |sc: &mut Scratch, a: usize| {
        system_columns(kp, recip, l_cube, sc, a);
        sc.touched.clone()
    };
    let one = |a: usize| columns(&mut l_pool.get(), a);
    let lists: Vec<Vec<u32>> = match par {
        Par::Seq => rows.map(one).collect(),
        Par::Rayon => rows.into_par_iter().map(one).collect(),
    };
    let ptr = row_ptr_of(lists.len(), |a| lists[a].len());
    (ptr, lists.into_iter().flatten().collect::<Vec<u32>>())
}

/// The state of the plane-by-plane pass that writes L: K's rows and the layers of sub-cell
/// gradients they come from, and K's finished planes when it is kept.
struct Planes<'a, V: Value> {
    k: &'a StiffnessRows<'a>,
    rows: &'a SystemRows<'a>,
    l_cube: Offsets,
    l_pool: &'a Pool,
    layers: LayerWindow<'a, V>,
    keep_stiffness: bool,
    kept: Vec<Vec<Mat3>>,
    par: Par,
}

impl<V: Value> Planes<'_, V> {
    /// Hands `emit` each lattice plane's rows of L in order with their writer; the window of
    /// K's last planes at the end.
    fn write(
        &mut self,
        emit: &mut dyn FnMut(Range<usize>, &RowWriter),
    ) -> Result<Window, MomentError> {
        let p = self.rows.particles;
        let (plane, nz) = (p.dims[0] * p.dims[1], p.dims[2]);
        let halo = usize::from(self.rows.reciprocal.is_some());
        let mut w = Window {
            plane_rows: plane,
            planes: VecDeque::new(),
        };
        // The next plane of K to compute.
        let (mut spare, mut next) = (Vec::new(), 0usize);
        for z in 0..nz {
            // K on planes z − halo ..= z + halo; an older plane dropped (its buffer reused),
            // or kept for K.
            while w.planes.front().is_some_and(|(q, _)| q + halo < z) {
                let (_, blocks) = w.planes.pop_front().expect("a plane");
                if self.keep_stiffness {
                    self.kept.push(blocks);
                } else {
                    spare = blocks;
                }
            }
            while next <= (z + halo).min(nz - 1) {
                self.layers.cover(next)?;
                let holders = self.layers.holders(next);
                let buffer = std::mem::take(&mut spare);
                let blocks = self
                    .k
                    .plane::<V>(&self.layers, &holders, next, buffer, self.par);
                w.planes.push_back((next, blocks));
                next += 1;
            }
            let plane_rows = SystemPlane {
                rows: self.rows,
                kp: &self.k.kp,
                w: &w,
                cube: self.l_cube,
            };
            let pool = self.l_pool;
            let write = |_: &mut (), a: usize, c: &mut [u32], v: &mut [[f64; 9]]| {
                plane_rows.write(&mut pool.get(), a, c, v)
            };
            emit(z * plane..(z + 1) * plane, &write);
        }
        Ok(w)
    }
}
