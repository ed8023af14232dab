//! The sub-cell layers a lattice plane of particles needs (crate::galerkin::system): the
//! gradients of the sub-cells are streamed layer by layer ([`LayerStream`]) and only the
//! layers whose face points can be within a support radius of the plane in use are held,
//! with, for each particle of the plane, the sub-cells that hold it ([`PlaneHolders`]).

use super::gradients::{Layer, LayerStream};
use super::shape::MomentError;
use super::strains::Value;
use spm_scene::Particles;
use std::collections::VecDeque;

/// A sub-cell holding a particle: the layer (index in the window), the sub-cell within the
/// layer and the position of the particle's entry in the layer.
#[derive(Clone, Copy, Debug)]
pub(super) struct Holder {
    pub layer: u32,
    pub sub: u32,
    pub entry: u32,
}

/// For each particle of one lattice plane (rows `first..first + ptr.len() − 1`), the
/// sub-cells that hold it, in increasing sub-cell order.
pub(super) struct PlaneHolders {
    first: usize,
    ptr: Vec<usize>,
    list: Vec<Holder>,
}

impl PlaneHolders {
    /// The holders of particle `a` (of the plane).
    pub fn row(&self, a: usize) -> &[Holder] {
        let k = a - self.first;
        &self.list[self.ptr[k]..self.ptr[k + 1]]
    }
}

/// The layers of sub-cells held for the lattice planes in use.
pub(super) struct LayerWindow<'a, V: Value> {
    stream: LayerStream<'a, V>,
    layers: VecDeque<Layer<V::Grad>>,
    /// The index of `layers[0]` among all layers.
    first: usize,
    /// Per lattice plane, the least z of its particles and of those of every later plane.
    zmin: Vec<f64>,
    /// Per lattice plane, the largest z of its particles.
    zmax: Vec<f64>,
    /// The support radius.
    r: f64,
    /// Particles per lattice plane.
    plane: usize,
}

impl<'a, V: Value> LayerWindow<'a, V> {
    pub fn new(p: &Particles, stream: LayerStream<'a, V>, r: f64) -> Self {
        let plane = p.dims[0] * p.dims[1];
        let nz = p.dims[2];
        let z_of = |q: usize| p.positions[q * plane..(q + 1) * plane].iter().map(|x| x[2]);
        let zmax = (0..nz)
            .map(|q| z_of(q).fold(f64::NEG_INFINITY, f64::max))
            .collect();
        let mut zmin: Vec<f64> = (0..nz)
            .map(|q| z_of(q).fold(f64::INFINITY, f64::min))
            .collect();
        for q in (0..nz.saturating_sub(1)).rev() {
            zmin[q] = zmin[q].min(zmin[q + 1]);
        }
        Self {
            stream,
            layers: VecDeque::new(),
            first: 0,
            zmin,
            zmax,
            r,
            plane,
        }
    }

    /// Makes the window hold every layer that can hold a particle of plane `z`, dropping
    /// those that can hold no particle of plane z or a later one: a layer between sub-cell
    /// edges e_t and e_{t+1} has its face points' z in [e_t, e_{t+1}], and a particle is in
    /// a support only closer than r.
    pub fn cover(&mut self, z: usize) -> Result<(), MomentError> {
        while !self.layers.is_empty() && self.stream.edge(self.first + 1) < self.zmin[z] - self.r {
            self.layers.pop_front();
            self.first += 1;
        }
        while self.stream.next_index() < self.stream.layers()
            && self.stream.edge(self.stream.next_index()) <= self.zmax[z] + self.r
        {
            if self.layers.is_empty() {
                self.first = self.stream.next_index();
            }
            let layer = self.stream.next_layer()?;
            self.layers.push_back(layer);
        }
        Ok(())
    }

    /// Layer `k` of the window.
    pub fn layer(&self, k: u32) -> &Layer<V::Grad> {
        &self.layers[k as usize]
    }

    /// The global index of sub-cell `h`.
    pub fn subcell(&self, h: Holder) -> usize {
        self.layers[h.layer as usize].s0 + h.sub as usize
    }

    /// The holders of the particles of plane `z` among the window's sub-cells (all of them
    /// once [`Self::cover`]`(z)`).
    pub fn holders(&self, z: usize) -> PlaneHolders {
        let first = z * self.plane;
        let rows = first..first + self.plane;
        let mut count = vec![0usize; self.plane + 1];
        for layer in &self.layers {
            for &i in &layer.cols {
                if rows.contains(&(i as usize)) {
                    count[i as usize - first + 1] += 1;
                }
            }
        }
        for k in 0..self.plane {
            count[k + 1] += count[k];
        }
        let mut fill = count.clone();
        let placeholder = Holder {
            layer: 0,
            sub: 0,
            entry: 0,
        };
        let mut list = vec![placeholder; count[self.plane]];
        for (k, layer) in self.layers.iter().enumerate() {
            for sub in 0..layer.len() {
                for e in layer.ptr[sub]..layer.ptr[sub + 1] {
                    let i = layer.cols[e] as usize;
                    if rows.contains(&i) {
                        list[fill[i - first]] = Holder {
                            layer: k as u32,
                            sub: sub as u32,
                            entry: e as u32,
                        };
                        fill[i - first] += 1;
                    }
                }
            }
        }
        PlaneHolders {
            first,
            ptr: count,
            list,
        }
    }
}
