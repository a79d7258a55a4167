//! The mesh of the bodies' rectangles: one Q9 element per lattice cell (the
//! cell of every TLSPH particle), nodes every dp / 2, numbered body by body
//! and row by row; which nodes the clamps hold; lumped masses.
//!
//! Particle p of the contract (coupling set, probes, snapshots) is element
//! p's centre node: the lattice's particles in the lattice's order.

use crate::element::{lumped_share, NODES, V2};
use crate::material::Material;
use sph::Rect;

#[derive(Clone, Debug)]
pub struct Mesh {
    pub dp: f64,
    /// Reference node positions.
    pub x0: Vec<V2>,
    /// Per element: its nine nodes (local k = 3 b + a, see `element`).
    pub elements: Vec<[u32; NODES]>,
    /// Per element (= particle): its body.
    pub body_of: Vec<u16>,
    /// Per node: its (element, local node) incidences in element order, as
    /// offsets into `incidence` (a gather in a fixed order: bit-for-bit the
    /// same sum whatever the thread count).
    pub incidence_start: Vec<usize>,
    pub incidence: Vec<(u32, u8)>,
    /// Lumped mass per node, kg/m.
    pub mass: Vec<f64>,
    /// Node held by a clamp.
    pub fixed: Vec<bool>,
    /// Per body: its rectangle, first element and cells across (nx, ny).
    pub blocks: Vec<(Rect, usize, usize, usize)>,
}

impl Mesh {
    /// The mesh of `rects` (one per body) at spacing dp.
    pub fn new(rects: &[Rect], materials: &[Material], dp: f64) -> Result<Mesh, String> {
        let mut m = Mesh { dp, x0: Vec::new(), elements: Vec::new(), body_of: Vec::new(), incidence_start: Vec::new(), incidence: Vec::new(), mass: Vec::new(), fixed: Vec::new(), blocks: Vec::new() };
        for (b, r) in rects.iter().enumerate() {
            let (nx, ny) = (sph::lattice::cells_across(r.width(), dp), sph::lattice::cells_across(r.height(), dp));
            if nx == 0 || ny == 0 {
                return Err(format!("bodies[{b}] holds no cell at dp = {dp}"));
            }
            let first_node = m.x0.len() as u32;
            let (cols, rows) = (2 * nx + 1, 2 * ny + 1);
            for j in 0..rows {
                for i in 0..cols {
                    m.x0.push(V2::new(r.x0 + i as f64 * 0.5 * dp, r.y0 + j as f64 * 0.5 * dp));
                }
            }
            m.blocks.push((*r, m.elements.len(), nx, ny));
            for cj in 0..ny {
                for ci in 0..nx {
                    m.elements.push(std::array::from_fn(|k| first_node + ((2 * cj + k / 3) * cols + 2 * ci + k % 3) as u32));
                    m.body_of.push(b as u16);
                }
            }
        }
        let n = m.x0.len();
        let mut count = vec![0usize; n + 1];
        for e in &m.elements {
            for &a in e {
                count[a as usize + 1] += 1;
            }
        }
        for a in 0..n {
            count[a + 1] += count[a];
        }
        m.incidence = vec![(0, 0); count[n]];
        let mut fill = count.clone();
        m.mass = vec![0.0; n];
        for (e, nodes) in m.elements.iter().enumerate() {
            let me = materials[m.body_of[e] as usize].rho0 * dp * dp;
            for (k, &a) in nodes.iter().enumerate() {
                m.incidence[fill[a as usize]] = (e as u32, k as u8);
                fill[a as usize] += 1;
                m.mass[a as usize] += me * lumped_share(k);
            }
        }
        m.incidence_start = count;
        m.fixed = vec![false; n];
        Ok(m)
    }

    /// Number of particles (elements).
    pub fn particles(&self) -> usize {
        self.elements.len()
    }

    /// Particle p's node (its element's centre).
    pub fn particle_node(&self, p: usize) -> usize {
        self.elements[p][4] as usize
    }

    /// Holds the nodes inside `r` or on its edges. Returns how many.
    pub fn clamp(&mut self, r: &Rect) -> usize {
        let eps = 1e-9 * self.dp;
        let grown = Rect::new(r.x0 - eps, r.y0 - eps, r.x1 + eps, r.y1 + eps);
        let mut held = 0;
        for (a, x) in self.x0.iter().enumerate() {
            if grown.contains(x.x, x.y) {
                self.fixed[a] = true;
                held += 1;
            }
        }
        held
    }

    /// The element holding the reference point (x, y) on body `b` (nearest
    /// cell if outside), and the point's natural coordinates there.
    pub fn locate(&self, b: usize, x: f64, y: f64) -> (usize, f64, f64) {
        let (r, first, nx, ny) = self.blocks[b];
        let (fx, fy) = ((x - r.x0) / self.dp, (y - r.y0) / self.dp);
        let ci = (fx.floor().max(0.0) as usize).min(nx - 1);
        let cj = (fy.floor().max(0.0) as usize).min(ny - 1);
        let xi = (2.0 * (fx - ci as f64) - 1.0).clamp(-1.0, 1.0);
        let eta = (2.0 * (fy - cj as f64) - 1.0).clamp(-1.0, 1.0);
        (first + cj * nx + ci, xi, eta)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::Law;

    #[test]
    fn mesh_of_a_rectangle() {
        let mat = Material::new(Law::StVenantKirchhoff, 1000.0, 1e6, 0.3, true);
        let m = Mesh::new(&[Rect::new(0.0, 0.0, 0.3, 0.1)], &[mat], 0.05).unwrap();
        assert_eq!((m.particles(), m.x0.len()), (12, 13 * 5));
        assert!((m.mass.iter().sum::<f64>() - 1000.0 * 0.03).abs() < 1e-12, "the lumped masses sum to the body's");
        // Particle 7 (cell (1, 1)) sits at the cell's centre, as the lattice's particle does.
        assert!((m.x0[m.particle_node(7)] - V2::new(0.075, 0.075)).norm() < 1e-15);
        assert_eq!(m.locate(0, 0.076, 0.074).0, 7);
    }
}
