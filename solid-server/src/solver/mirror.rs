//! The mirror clamp (option `mirror_clamp`): the ghosts that make the
//! displacement field odd about a clamp's boundary.

use super::*;
use sph::Shape;

/// A mirror ghost: a clamped particle and the weights of its image, the
/// point whose displacement it takes with the sign flipped: one weight of 1
/// where a free particle sits at the image, else the linear fit there.
pub(super) type Ghost = (usize, Vec<(usize, f64)>);

/// A clamp's region as the mirror reads it: a box (a 2-D rectangle, a 3-D
/// box) whose faces mirror, or (2-D) a circle or polygon.
pub(super) enum ClampRegion<const D: usize> {
    Box(Aabb<D>),
    Shape(Shape),
}

/// The mirror clamp's ghosts. A box clamp's faces are the faces of its
/// region with free particles of the same body just beyond them, and
/// each clamped particle within the kernel support of a face is mirrored
/// across the nearest face. A circle or polygon clamp (2-D) mirrors each clamped
/// particle within the support of its boundary across the boundary's nearest
/// point, where free particles of the body lie beyond it. The image's
/// displacement is a particle's where one sits there (a face midway between
/// two rows), else the linear moving-least-squares fit over the body's free
/// particles within the kernel's support of the image.
pub(super) fn mirror_ghosts<const D: usize>(clamps: &[ClampRegion<D>], x0: &[Vector<D>], body_of: &[u16], clamped: &[bool], grid: &CellGrid<D>, xs: [&[f64]; D], kernel: &Kernel, dp: f64) -> Result<Vec<Ghost>, SolidError> {
    let n = x0.len();
    let support = kernel.support();
    let coord = |p: &Vector<D>, axis: usize| p[axis];
    let mut taken = vec![false; n];
    let mut out = Vec::new();
    // The image's weights: a free particle of the body at m, or the fit.
    let image_of = |j: usize, m: Vector<D>| -> Option<Vec<(usize, f64)>> {
        let (mut exact, mut ids) = (None, Vec::new());
        grid.for_each_neighbour(crate::math::array(&m), support * support, xs, |k, _, r2| {
            if !clamped[k] && body_of[k] == body_of[j] {
                if r2 <= (1e-3 * dp).powi(2) {
                    exact = Some(k);
                }
                ids.push(k);
            }
        });
        if let Some(k) = exact {
            return Some(vec![(k, 1.0)]);
        }
        ids.sort_unstable();
        // The image must lie among free particles, not beyond the body.
        let near = ids.iter().any(|&k| (x0[k] - m).norm() < dp);
        if near {
            super::setup::linear_fit_at(m, ids, x0, kernel)
        } else {
            None
        }
    };
    for (c, region) in clamps.iter().enumerate() {
        let shape = match region {
            ClampRegion::Shape(shape) => shape,
            ClampRegion::Box(r) => {
                // Within the box across every axis but `axis`.
                let across = |p: &Vector<D>, axis: usize| (0..D).filter(|&a| a != axis).all(|a| p[a] >= r.lo[a] && p[a] <= r.hi[a]);
                // (axis, coordinate of the face, outward sign)
                let faces: Vec<(usize, f64, f64)> = (0..D)
                    .flat_map(|axis| [(axis, r.lo[axis], -1.0), (axis, r.hi[axis], 1.0)])
                    .filter(|&(axis, e, sgn)| {
                        (0..n).any(|i| {
                            let d = (coord(&x0[i], axis) - e) * sgn;
                            !clamped[i] && d > 0.0 && d < dp && across(&x0[i], axis)
                        })
                    })
                    .collect();
                for j in 0..n {
                    if !clamped[j] || taken[j] || !r.contains(&crate::math::array(&x0[j])) {
                        continue;
                    }
                    let Some(&(axis, e, _)) =
                        faces.iter().filter(|&&(axis, e, sgn)| (e - coord(&x0[j], axis)) * sgn < support).min_by(|a, b| ((a.1 - coord(&x0[j], a.0)) * a.2).total_cmp(&((b.1 - coord(&x0[j], b.0)) * b.2)))
                    else {
                        continue;
                    };
                    let mut m = x0[j];
                    m[axis] = 2.0 * e - m[axis];
                    let Some(img) = image_of(j, m) else {
                        let at = m.iter().map(|v| format!("{v:.6}")).collect::<Vec<_>>().join(", ");
                        return Err(SolidError::Config(format!(
                            "clamps[{c}]: mirror_clamp cannot read the body at ({at}), the image of clamped particle {j} across the face {} = {e}: the free particles there do not fix a plane",
                            ["x", "y", "z"][axis]
                        )));
                    };
                    taken[j] = true;
                    out.push((j, img));
                }
                continue;
            }
        };
        for j in 0..n {
            if !clamped[j] || taken[j] || !shape.contains(x0[j][0], x0[j][1]) {
                continue;
            }
            let (q, d) = shape.nearest_boundary(x0[j][0], x0[j][1]);
            if d >= support {
                continue;
            }
            // Boundary facing no free particle of the body: the particle stays held.
            let mut m = x0[j];
            m[0] = 2.0 * q[0] - x0[j][0];
            m[1] = 2.0 * q[1] - x0[j][1];
            if let Some(img) = image_of(j, m) {
                taken[j] = true;
                out.push((j, img));
            }
        }
    }
    Ok(out)
}
