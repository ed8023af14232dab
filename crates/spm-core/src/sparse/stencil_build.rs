//! [`StencilBuilder`]: a [`StencilBlockCsr`] built from its rows in order, a chunk at a
//! time, so that an assembly can stream rows into it and never hold the whole matrix as
//! blocks ([`StencilBlockCsr::from_blocks`] is the builder fed one chunk).
//!
//! A row r is compared with `bound_r = tolerance × max|L|` over the rows up to r (the rows
//! pushed so far and r's chunk up to r): the same bound whichever way the rows are chunked,
//! and never above `tolerance × max|L|`, so the product's error bound stays
//! `tolerance × max|L| × Σ|x|` per row. A block whose values (rounded to `T`) are all within
//! `bound_r` of 0 is *negligible* in row r. Rows are grouped by the pattern of column offsets
//! of their other blocks; within a pattern a row joins the first class, in founding order, whose
//! values it matches within `bound_r`, or founds a new one (its own values, significant at its
//! own bound; at most 4096 per pattern). Rows are matched against the classes founded before
//! their chunk in parallel, and only the rows that match none are taken in order (against the
//! classes their chunk founded): the same classes as one row at a time, for any thread count. A class of fewer
//! than 2 rows is dropped, its row stored explicitly; the classes are numbered by their
//! founding row.

use super::block::BlockCsr;
use super::kernels::BlockValue;
use super::stencil::{StencilBlockCsr, CLASS};
use crate::{Par, Real};
use rayon::prelude::*;
use std::collections::HashMap;

/// Candidate classes kept per pattern of column offsets: a row that matches none of them
/// (and finds the list full) is stored explicitly.
const CANDIDATES_PER_PATTERN: usize = 4096;

/// Rows a class needs to be kept (fewer: its rows are stored explicitly, where one copy of
/// the blocks costs no more than the class would).
const MIN_CLASS_ROWS: usize = 2;

/// A candidate class: its founding row (a copy of all its blocks, and the bound they were
/// judged significant at), how many rows joined it, and their largest deviation.
struct Founder {
    row: usize,
    cols: Vec<u32>,
    blocks: Vec<[Real; 9]>,
    bound: Real,
    rows: usize,
    deviation: Real,
}

impl Founder {
    /// The founder's non-negligible blocks with their column offsets.
    fn significant<T: BlockValue>(&self) -> impl Iterator<Item = (i64, &[Real; 9])> + '_ {
        significant::<T>(self.row, &self.cols, &self.blocks, self.bound)
    }
}

/// The candidates of one pattern.
#[derive(Default)]
struct Pattern {
    founders: Vec<Founder>,
}

/// A pattern's slot, its candidates and the chunk's rows of it with their class (and
/// deviation) when found.
type Work = (usize, Pattern, Vec<(usize, Option<(usize, Real)>)>);

/// Where a row went: a candidate (pattern slot, index in it), or the explicit rows.
#[derive(Clone, Copy)]
enum Assigned {
    Class(u32, u32),
    Explicit,
}

/// A [`StencilBlockCsr`] under construction from its rows in order (module docs).
pub struct StencilBuilder<T> {
    nrows: usize,
    ncols: usize,
    tolerance: Real,
    /// max|L| over the rows pushed.
    scale: Real,
    slots: HashMap<u64, usize>,
    patterns: Vec<Pattern>,
    assigned: Vec<Assigned>,
    /// The rows stored explicitly as pushed, in order.
    explicit_rows: Vec<usize>,
    row_ptr: Vec<usize>,
    cols: Vec<u32>,
    blocks: Vec<[T; 9]>,
}

impl<T: BlockValue> StencilBuilder<T> {
    /// A builder of an `nrows × ncols` block matrix with `tolerance` relative to max|L|.
    pub fn new(nrows: usize, ncols: usize, tolerance: Real) -> Self {
        Self {
            nrows,
            ncols,
            tolerance,
            scale: 0.0,
            slots: HashMap::new(),
            patterns: Vec::new(),
            assigned: Vec::with_capacity(nrows),
            explicit_rows: Vec::new(),
            row_ptr: vec![0],
            cols: Vec::new(),
            blocks: Vec::new(),
        }
    }

    /// Rows pushed so far.
    pub fn rows(&self) -> usize {
        self.assigned.len()
    }

    /// Appends the rows of `chunk` (rows `self.rows()..`, global columns): patterns are
    /// processed in parallel with `Par::Rayon`, the rows of one pattern in order, so the
    /// result is the same for any thread count and any chunking.
    ///
    /// # Panics
    /// If the chunk's columns are not the matrix's, or it has more rows than are left.
    pub fn push(&mut self, chunk: &BlockCsr, par: Par) {
        let first = self.rows();
        assert_eq!(chunk.ncols(), self.ncols, "StencilBuilder: columns");
        assert!(first + chunk.nrows() <= self.nrows, "StencilBuilder: rows");
        let m = chunk.nrows();
        let row_max = |i: usize| {
            let (s, e) = (chunk.row_ptr()[i], chunk.row_ptr()[i + 1]);
            chunk.blocks()[s..e]
                .iter()
                .flatten()
                .fold(0.0_f64, |m, &v| m.max(v.abs()))
        };
        let maxima: Vec<Real> = match par {
            Par::Seq => (0..m).map(row_max).collect(),
            Par::Rayon => (0..m).into_par_iter().map(row_max).collect(),
        };
        let mut bounds = Vec::with_capacity(m);
        for v in maxima {
            self.scale = self.scale.max(v);
            bounds.push(self.tolerance * self.scale);
        }
        let row = |i: usize| {
            let (s, e) = (chunk.row_ptr()[i], chunk.row_ptr()[i + 1]);
            (&chunk.cols()[s..e], &chunk.blocks()[s..e])
        };
        // FNV-1a of the offsets of the non-negligible blocks: groups rows by pattern (the
        // values are compared per row). (Not the assembled pattern: blocks at exactly the
        // support's reach come and go with the rounding of the positions.)
        let hash = |i: usize| {
            let (c, b) = row(i);
            significant::<T>(first + i, c, b, bounds[i])
                .fold(0xcbf2_9ce4_8422_2325_u64, |h, (o, _)| {
                    (h ^ o as u64).wrapping_mul(0x0000_0100_0000_01b3)
                })
        };
        let hashes: Vec<u64> = match par {
            Par::Seq => (0..m).map(hash).collect(),
            Par::Rayon => (0..m).into_par_iter().map(hash).collect(),
        };
        // The chunk's rows of each pattern, patterns in the order they first appear.
        let mut groups: Vec<(usize, Vec<usize>)> = Vec::new();
        let mut local: HashMap<usize, usize> = HashMap::new();
        for (i, h) in hashes.into_iter().enumerate() {
            let next = self.patterns.len();
            let slot = *self.slots.entry(h).or_insert(next);
            if slot == next {
                self.patterns.push(Pattern::default());
            }
            let g = *local.entry(slot).or_insert_with(|| {
                groups.push((slot, Vec::new()));
                groups.len() - 1
            });
            groups[g].1.push(i);
        }
        // Each row against its pattern's classes founded before this chunk, in parallel.
        let mut slot_of = vec![0usize; m];
        for (slot, rows) in &groups {
            for &i in rows {
                slot_of[i] = *slot;
            }
        }
        let before: Vec<usize> = self.patterns.iter().map(|p| p.founders.len()).collect();
        let patterns = &self.patterns;
        let earlier = |i: usize| {
            let (c, b) = row(i);
            let fs = &patterns[slot_of[i]].founders[..before[slot_of[i]]];
            first_match::<T>(fs, 0, first + i, c, b, bounds[i])
        };
        let got: Vec<Option<(usize, Real)>> = match par {
            Par::Seq => (0..m).map(earlier).collect(),
            Par::Rayon => (0..m).into_par_iter().map(earlier).collect(),
        };
        // The others in order within their pattern: the classes this chunk founded, or a new
        // one (patterns in parallel).
        let mut work: Vec<Work> = groups
            .into_iter()
            .map(|(slot, rows)| {
                let rows = rows.into_iter().map(|i| (i, got[i])).collect();
                (slot, std::mem::take(&mut self.patterns[slot]), rows)
            })
            .collect();
        let later = |(slot, pattern, rows): &mut Work| {
            for (i, hit) in rows.iter_mut().filter(|(_, h)| h.is_none()) {
                let (c, b) = row(*i);
                *hit = found_or_join::<T>(pattern, before[*slot], first + *i, c, b, bounds[*i]);
            }
        };
        match par {
            Par::Seq => work.iter_mut().for_each(later),
            Par::Rayon => work.par_iter_mut().for_each(later),
        }
        self.assigned.resize(first + m, Assigned::Explicit);
        for (slot, mut pattern, rows) in work {
            for (i, hit) in rows {
                if let Some((k, d)) = hit {
                    let f = &mut pattern.founders[k];
                    // A founder counts itself when it is founded.
                    if f.row != first + i {
                        f.rows += 1;
                        f.deviation = f.deviation.max(d);
                    }
                    self.assigned[first + i] = Assigned::Class(slot as u32, k as u32);
                }
            }
            self.patterns[slot] = pattern;
        }
        for i in 0..m {
            if let Assigned::Explicit = self.assigned[first + i] {
                let (c, b) = row(i);
                self.explicit_rows.push(first + i);
                self.cols.extend_from_slice(c);
                self.blocks.extend(b.iter().map(|v| v.map(T::from_real)));
                self.row_ptr.push(self.cols.len());
            }
        }
    }

    /// The matrix (every row pushed).
    ///
    /// # Panics
    /// If rows are missing.
    pub fn finish(self) -> StencilBlockCsr<T> {
        assert_eq!(self.rows(), self.nrows, "StencilBuilder: rows missing");
        // The kept classes, numbered by their founding row.
        let mut kept: Vec<(usize, usize, usize)> = Vec::new();
        for (s, p) in self.patterns.iter().enumerate() {
            for (k, f) in p.founders.iter().enumerate() {
                if f.rows >= MIN_CLASS_ROWS {
                    kept.push((f.row, s, k));
                }
            }
        }
        kept.sort_unstable();
        let mut number: HashMap<(usize, usize), u32> = HashMap::with_capacity(kept.len());
        let (mut class_ptr, mut offsets, mut stencil) = (vec![0], Vec::new(), Vec::new());
        let mut deviation = 0.0_f64;
        for (i, &(_, s, k)) in kept.iter().enumerate() {
            number.insert((s, k), i as u32);
            let f = &self.patterns[s].founders[k];
            deviation = deviation.max(f.deviation);
            for (o, b) in f.significant::<T>() {
                offsets.push(o);
                stencil.push(b.map(|v| T::from_real(v).into()));
            }
            class_ptr.push(offsets.len());
        }
        // The explicit rows in order: those pushed so, and the founders of dropped classes.
        let mut row_map = Vec::with_capacity(self.nrows);
        let mut row_ptr = vec![0];
        let (mut cols, mut blocks) = (Vec::new(), Vec::new());
        let mut pushed = 0usize;
        for (r, a) in self.assigned.iter().enumerate() {
            let class = match *a {
                Assigned::Class(s, k) => Some((s as usize, k as usize)),
                Assigned::Explicit => None,
            };
            if let Some(&c) = class.and_then(|sk| number.get(&sk)) {
                row_map.push(CLASS | c);
                continue;
            }
            row_map.push((row_ptr.len() - 1) as u32);
            match class {
                Some((s, k)) => {
                    let f = &self.patterns[s].founders[k];
                    debug_assert_eq!(f.row, r, "a dropped class holds its founder only");
                    cols.extend_from_slice(&f.cols);
                    blocks.extend(f.blocks.iter().map(|v| v.map(T::from_real)));
                }
                None => {
                    let (s, e) = (self.row_ptr[pushed], self.row_ptr[pushed + 1]);
                    cols.extend_from_slice(&self.cols[s..e]);
                    blocks.extend_from_slice(&self.blocks[s..e]);
                    pushed += 1;
                }
            }
            row_ptr.push(cols.len());
        }
        StencilBlockCsr::from_parts(
            (self.nrows, self.ncols),
            (class_ptr, offsets, stencil),
            row_map,
            (row_ptr, cols, blocks),
            if self.scale > 0.0 {
                deviation / self.scale
            } else {
                0.0
            },
        )
    }
}

/// The non-negligible blocks of row r (as rounded to `T`) with their column offsets.
fn significant<'a, T: BlockValue>(
    r: usize,
    cols: &'a [u32],
    blocks: &'a [[Real; 9]],
    bound: Real,
) -> impl Iterator<Item = (i64, &'a [Real; 9])> + 'a {
    cols.iter()
        .zip(blocks)
        .filter(move |(_, b)| b.iter().any(|&v| !(T::from_real(v).into().abs() <= bound)))
        .map(move |(&c, b)| (c as i64 - r as i64, b))
}

/// The first of `founders[from..]` whose class row r matches, with its deviation.
fn first_match<T: BlockValue>(
    founders: &[Founder],
    from: usize,
    r: usize,
    cols: &[u32],
    blocks: &[[Real; 9]],
    bound: Real,
) -> Option<(usize, Real)> {
    (from..founders.len())
        .find_map(|k| deviation::<T>(r, cols, blocks, &founders[k], bound).map(|d| (k, d)))
}

/// Row r, which matches none of its pattern's first `before` classes: the first later class
/// it matches, or a new one it founds, or `None` when the candidates are full.
fn found_or_join<T: BlockValue>(
    pattern: &mut Pattern,
    before: usize,
    r: usize,
    cols: &[u32],
    blocks: &[[Real; 9]],
    bound: Real,
) -> Option<(usize, Real)> {
    if let Some(hit) = first_match::<T>(&pattern.founders, before, r, cols, blocks, bound) {
        return Some(hit);
    }
    (pattern.founders.len() < CANDIDATES_PER_PATTERN).then(|| {
        pattern.founders.push(Founder {
            row: r,
            cols: cols.to_vec(),
            blocks: blocks.to_vec(),
            bound,
            rows: 1,
            deviation: 0.0,
        });
        (pattern.founders.len() - 1, 0.0)
    })
}

/// Whether row `r` matches the class of founder `f` (the same pattern of non-negligible
/// offsets, values within `bound` once rounded to `T`): then its largest deviation (or
/// dropped negligible value), else `None`.
fn deviation<T: BlockValue>(
    r: usize,
    cols: &[u32],
    blocks: &[[Real; 9]],
    f: &Founder,
    bound: Real,
) -> Option<Real> {
    let mut class = f.significant::<T>();
    let mut dev = 0.0_f64;
    let mut next = class.next();
    for (&c, b) in cols.iter().zip(blocks) {
        let o = c as i64 - r as i64;
        let t = b.map(T::from_real);
        match next {
            Some((fo, fb)) if fo == o => {
                for (v, w) in t.iter().zip(fb) {
                    dev = dev.max(((*v).into() - T::from_real(*w).into()).abs());
                }
                next = class.next();
            }
            _ => dev = dev.max(t.iter().fold(0.0, |m, &v| m.max(v.into().abs()))),
        }
        if !(dev <= bound) {
            return None;
        }
    }
    next.is_none().then_some(dev)
}
