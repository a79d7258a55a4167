//! The mirror clamp (option `mirror_clamp`): the ghosts that make the
//! displacement field odd about a clamp's boundary.

use super::*;
use sph::Shape;

/// A mirror ghost: a clamped particle and the weights of its image, the
/// point whose displacement it takes with the sign flipped: one weight of 1
/// where a free particle sits at the image, else the linear fit there.
pub(super) type Ghost = (usize, Vec<(usize, f64)>);

/// The mirror clamp's ghosts. A rectangular clamp's faces are the edges of
/// its region with free particles of the same body just beyond them, and
/// each clamped particle within the kernel support of a face is mirrored
/// across the nearest face. A circle or polygon clamp mirrors each clamped
/// particle within the support of its boundary across the boundary's nearest
/// point, where free particles of the body lie beyond it. The image's
/// displacement is a particle's where one sits there (a face midway between
/// two rows), else the linear moving-least-squares fit over the body's free
/// particles within the kernel's support of the image.
#[allow(clippy::too_many_arguments)]
pub(super) fn mirror_ghosts(clamps: &[Shape], x0: &[V2], body_of: &[u16], clamped: &[bool], grid: &CellGrid<2>, xs: &[f64], ys: &[f64], kernel: &Kernel, dp: f64) -> Result<Vec<Ghost>, SolidError> {
    let n = x0.len();
    let support = kernel.support();
    let coord = |p: &V2, axis: usize| if axis == 0 { p.x } else { p.y };
    let mut taken = vec![false; n];
    let mut out = Vec::new();
    // The image's weights: a free particle of the body at m, or the fit.
    let image_of = |j: usize, m: V2| -> Option<Vec<(usize, f64)>> {
        let (mut exact, mut ids) = (None, Vec::new());
        grid.for_each_neighbour([m.x, m.y], support * support, [xs, ys], |k, _, r2| {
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
    for (c, shape) in clamps.iter().enumerate() {
        if let Shape::Rect(r) = shape {
            let across = |p: &V2, axis: usize| if axis == 0 { p.y >= r.y0 && p.y <= r.y1 } else { p.x >= r.x0 && p.x <= r.x1 };
            // (axis, coordinate of the edge, outward sign)
            let faces: Vec<(usize, f64, f64)> = [(0, r.x0, -1.0), (0, r.x1, 1.0), (1, r.y0, -1.0), (1, r.y1, 1.0)]
                .into_iter()
                .filter(|&(axis, e, sgn)| {
                    (0..n).any(|i| {
                        let d = (coord(&x0[i], axis) - e) * sgn;
                        !clamped[i] && d > 0.0 && d < dp && across(&x0[i], axis)
                    })
                })
                .collect();
            for j in 0..n {
                if !clamped[j] || taken[j] || !r.contains(x0[j].x, x0[j].y) {
                    continue;
                }
                let Some(&(axis, e, _)) =
                    faces.iter().filter(|&&(axis, e, sgn)| (e - coord(&x0[j], axis)) * sgn < support).min_by(|a, b| ((a.1 - coord(&x0[j], a.0)) * a.2).total_cmp(&((b.1 - coord(&x0[j], b.0)) * b.2)))
                else {
                    continue;
                };
                let mut m = x0[j];
                if axis == 0 {
                    m.x = 2.0 * e - m.x;
                } else {
                    m.y = 2.0 * e - m.y;
                }
                let Some(img) = image_of(j, m) else {
                    let name = if axis == 0 { "x" } else { "y" };
                    return Err(SolidError::Config(format!(
                        "clamps[{c}]: mirror_clamp cannot read the body at ({:.6}, {:.6}), the image of clamped particle {j} across the face {name} = {e}: the free particles there do not fix a plane",
                        m.x, m.y
                    )));
                };
                taken[j] = true;
                out.push((j, img));
            }
            continue;
        }
        for j in 0..n {
            if !clamped[j] || taken[j] || !shape.contains(x0[j].x, x0[j].y) {
                continue;
            }
            let (q, d) = shape.nearest_boundary(x0[j].x, x0[j].y);
            if d >= support {
                continue;
            }
            // Boundary facing no free particle of the body: the particle stays held.
            if let Some(img) = image_of(j, V2::new(2.0 * q[0] - x0[j].x, 2.0 * q[1] - x0[j].y)) {
                taken[j] = true;
                out.push((j, img));
            }
        }
    }
    Ok(out)
}
