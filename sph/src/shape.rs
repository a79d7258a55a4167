//! Regions of the plane that walls and clamps are made of: rectangles,
//! circles and polygons.

use crate::lattice::{fill_rect, Rect};

#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    Rect(Rect),
    Circle {
        cx: f64,
        cy: f64,
        r: f64,
    },
    /// A simple polygon, its vertices in order (either sense), closed implicitly.
    Polygon(Vec<[f64; 2]>),
}

impl Shape {
    /// Whether (x, y) is inside (the boundary counts as inside).
    pub fn contains(&self, x: f64, y: f64) -> bool {
        match self {
            Shape::Rect(r) => r.contains(x, y),
            Shape::Circle { cx, cy, r } => (x - cx).powi(2) + (y - cy).powi(2) <= r * r,
            Shape::Polygon(v) => {
                // Even-odd rule, with points on an edge counted inside.
                let (q, _) = nearest_on_polygon(v, x, y);
                if (q[0] - x).abs() <= 1e-12 && (q[1] - y).abs() <= 1e-12 {
                    return true;
                }
                let mut inside = false;
                for k in 0..v.len() {
                    let (a, b) = (v[k], v[(k + 1) % v.len()]);
                    if (a[1] > y) != (b[1] > y) && x < a[0] + (y - a[1]) * (b[0] - a[0]) / (b[1] - a[1]) {
                        inside = !inside;
                    }
                }
                inside
            }
        }
    }

    /// The smallest axis-aligned rectangle holding the shape.
    pub fn bounds(&self) -> Rect {
        match self {
            Shape::Rect(r) => *r,
            Shape::Circle { cx, cy, r } => Rect::new(cx - r, cy - r, cx + r, cy + r),
            Shape::Polygon(v) => {
                let f = |k: usize, pick: fn(f64, f64) -> f64, init: f64| v.iter().map(|p| p[k]).fold(init, pick);
                Rect::new(f(0, f64::min, f64::MAX), f(1, f64::min, f64::MAX), f(0, f64::max, f64::MIN), f(1, f64::max, f64::MIN))
            }
        }
    }

    /// The point of the boundary nearest (x, y), and the distance to it.
    pub fn nearest_boundary(&self, x: f64, y: f64) -> ([f64; 2], f64) {
        match self {
            Shape::Rect(r) => nearest_on_polygon(&[[r.x0, r.y0], [r.x1, r.y0], [r.x1, r.y1], [r.x0, r.y1]], x, y),
            Shape::Circle { cx, cy, r } => {
                let (dx, dy) = (x - cx, y - cy);
                let d = (dx * dx + dy * dy).sqrt();
                // The centre is equally far from every point of the circle: take +x.
                let (ux, uy) = if d > 0.0 { (dx / d, dy / d) } else { (1.0, 0.0) };
                ([cx + r * ux, cy + r * uy], (d - r).abs())
            }
            Shape::Polygon(v) => nearest_on_polygon(v, x, y),
        }
    }

    /// The points of a lattice of spacing dp (from the shape's bounds'
    /// lower-left corner, dp / 2 in) that lie inside the shape.
    pub fn fill(&self, dp: f64) -> Vec<[f64; 2]> {
        fill_rect(&self.bounds(), dp).into_iter().filter(|p| self.contains(p[0], p[1])).collect()
    }

    /// Why the shape is not a region, if it is not one.
    pub fn invalid(&self) -> Option<String> {
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        match self {
            Shape::Rect(r) if !(finite(&[r.x0, r.y0, r.x1, r.y1]) && r.x1 > r.x0 && r.y1 > r.y0) => Some("a rectangle needs finite x1 > x0 and y1 > y0".into()),
            Shape::Circle { cx, cy, r } if !(finite(&[*cx, *cy, *r]) && *r > 0.0) => Some("a circle needs a finite centre and a radius > 0".into()),
            Shape::Polygon(v) if v.len() < 3 || !v.iter().all(|p| finite(p)) => Some("a polygon needs at least three finite vertices".into()),
            Shape::Polygon(v) if polygon_area(v).abs() <= 0.0 => Some("a polygon needs a non-zero area".into()),
            _ => None,
        }
    }
}

fn polygon_area(v: &[[f64; 2]]) -> f64 {
    0.5 * (0..v.len()).map(|k| v[k][0] * v[(k + 1) % v.len()][1] - v[(k + 1) % v.len()][0] * v[k][1]).sum::<f64>()
}

fn nearest_on_polygon(v: &[[f64; 2]], x: f64, y: f64) -> ([f64; 2], f64) {
    let mut best = ([f64::NAN; 2], f64::INFINITY);
    for k in 0..v.len() {
        let (a, b) = (v[k], v[(k + 1) % v.len()]);
        let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
        let len2 = ex * ex + ey * ey;
        let s = if len2 > 0.0 { (((x - a[0]) * ex + (y - a[1]) * ey) / len2).clamp(0.0, 1.0) } else { 0.0 };
        let q = [a[0] + s * ex, a[1] + s * ey];
        let d = ((x - q[0]).powi(2) + (y - q[1]).powi(2)).sqrt();
        if d < best.1 {
            best = (q, d);
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Inside, bounds and nearest boundary point of each kind; a lattice
    /// filling a circle holds about its area over dp^2.
    #[test]
    fn shapes_answer_inside_and_nearest_boundary() {
        let c = Shape::Circle { cx: 1.0, cy: 2.0, r: 0.5 };
        assert!(c.contains(1.2, 2.2) && !c.contains(1.4, 2.4));
        let (q, d) = c.nearest_boundary(1.0, 2.2);
        assert!((q[0] - 1.0).abs() < 1e-15 && (q[1] - 2.5).abs() < 1e-15 && (d - 0.3).abs() < 1e-15);
        let n = c.fill(0.01).len() as f64;
        assert!((n * 1e-4 / (std::f64::consts::PI * 0.25) - 1.0).abs() < 0.01, "{n}");
        // An L-shaped polygon, clockwise.
        let p = Shape::Polygon(vec![[0.0, 0.0], [0.0, 2.0], [1.0, 2.0], [1.0, 1.0], [2.0, 1.0], [2.0, 0.0]]);
        assert!(p.contains(0.5, 1.5) && p.contains(1.5, 0.5) && !p.contains(1.5, 1.5) && p.contains(2.0, 0.5));
        let (q, d) = p.nearest_boundary(1.5, 1.2);
        assert!((q[0] - 1.5).abs() < 1e-15 && (q[1] - 1.0).abs() < 1e-15 && (d - 0.2).abs() < 1e-12);
        assert_eq!(p.bounds(), Rect::new(0.0, 0.0, 2.0, 2.0));
        assert!(Shape::Polygon(vec![[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]]).invalid().is_some());
        assert!(Shape::Circle { cx: 0.0, cy: 0.0, r: 0.0 }.invalid().is_some());
    }
}
