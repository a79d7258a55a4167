//! A case's regions (rectangles, circles, polygons), and what its geometry
//! makes once the fluid has said how far its kernel reaches
//! (`FluidDescription`, the fluid's Describe answer): a tank's wall
//! rectangles, and the walls too thin for that reach.

use super::{LoadedCase, Tank, R4};
use cosim_proto as pb;
use schemars::JsonSchema;
use serde::Deserialize;

/// A wall or a clamp: a rectangle `[x0, y0, x1, y1]`, a circle
/// `{ circle = [cx, cy, r] }` or a polygon `{ polygon = [[x, y], ...] }`
/// (vertices in order, either sense), m; in a 3-D case a box
/// `[x0, y0, z0, x1, y1, z1]`, or a circle or polygon extruded over
/// `z = [z0, z1]` (a circle: a vertical cylinder).
#[derive(Debug, Clone, PartialEq, Deserialize, JsonSchema)]
#[serde(untagged, expecting = "a rectangle [x0, y0, x1, y1], { circle = [cx, cy, r] }, { polygon = [[x, y], ...] } or (3-D) a box [x0, y0, z0, x1, y1, z1] or a circle or polygon with z = [z0, z1]")]
pub enum Region {
    Rect(R4),
    Box([f64; 6]),
    Circle {
        circle: [f64; 3],
        #[serde(default)]
        z: Option<[f64; 2]>,
    },
    Polygon {
        polygon: Vec<[f64; 2]>,
        #[serde(default)]
        z: Option<[f64; 2]>,
    },
}

impl Region {
    pub fn rect(&self) -> Option<&R4> {
        match self {
            Region::Rect(r) => Some(r),
            _ => None,
        }
    }
    /// The box of a 3-D case's wall.
    pub fn boxed(&self) -> Option<&[f64; 6]> {
        match self {
            Region::Box(b) => Some(b),
            _ => None,
        }
    }
    /// The plane shape (a 3-D box: its x-y rectangle; 3-D walls are checked as boxes).
    pub fn shape(&self) -> sph::Shape {
        match self {
            Region::Rect(r) => sph::Shape::Rect(sph::Rect::new(r[0], r[1], r[2], r[3])),
            Region::Box(b) => sph::Shape::Rect(sph::Rect::new(b[0], b[1], b[3], b[4])),
            Region::Circle { circle: [cx, cy, r], .. } => sph::Shape::Circle { cx: *cx, cy: *cy, r: *r },
            Region::Polygon { polygon, .. } => sph::Shape::Polygon(polygon.clone()),
        }
    }
    /// A circle's or a polygon's z extent (3-D).
    pub fn extent_z(&self) -> Option<[f64; 2]> {
        match self {
            Region::Circle { z, .. } | Region::Polygon { z, .. } => *z,
            _ => None,
        }
    }
    /// The contract's shape (a rectangle goes as a `Rect` where one is taken).
    pub fn pb(&self) -> pb::Shape {
        use pb::shape::Kind;
        let kind = match self {
            Region::Rect(r) => Kind::Rect(pb::Rect { x0: r[0], y0: r[1], x1: r[2], y1: r[3], ..Default::default() }),
            Region::Box(b) => Kind::Rect(pb::Rect { x0: b[0], y0: b[1], z0: b[2], x1: b[3], y1: b[4], z1: b[5] }),
            Region::Circle { circle: [cx, cy, r], .. } => Kind::Circle(pb::Circle { cx: *cx, cy: *cy, r: *r }),
            Region::Polygon { polygon, .. } => Kind::Polygon(pb::Polygon { x: polygon.iter().map(|p| p[0]).collect(), y: polygon.iter().map(|p| p[1]).collect() }),
        };
        let [z0, z1] = self.extent_z().unwrap_or([0.0; 2]);
        pb::Shape { kind: Some(kind), z0, z1 }
    }
}

/// The five walls of an open 3-D tank (a floor under the whole tank, then
/// the sides at x0 and x1 and those at y0 and y1 between them), `layers`
/// particle rows thick at spacing dp, outside its interior. Along a periodic
/// axis the tank has no sides, and the others span its interior exactly
/// (they meet their images across the faces).
pub fn tank_walls_3d(t: &Tank, dp: f64, layers: u32, periodic: [bool; 2]) -> Vec<pb::Rect> {
    let lt = layers as f64 * dp;
    let o = t.origin_at(3);
    let (w, b, h) = (t.width, t.breadth.unwrap_or(0.0), t.height);
    let bx = |lo: [f64; 3], hi: [f64; 3]| pb::Rect { x0: o[0] + lo[0], y0: o[1] + lo[1], z0: o[2] + lo[2], x1: o[0] + hi[0], y1: o[1] + hi[1], z1: o[2] + hi[2] };
    let [ex, ey] = periodic.map(|p| if p { 0.0 } else { lt });
    let mut walls = vec![bx([-ex, -ey, -lt], [w + ex, b + ey, 0.0])];
    if !periodic[0] {
        walls.push(bx([-lt, -ey, 0.0], [0.0, b + ey, h]));
        walls.push(bx([w, -ey, 0.0], [w + lt, b + ey, h]));
    }
    if !periodic[1] {
        walls.push(bx([0.0, -lt, 0.0], [w, 0.0, h]));
        walls.push(bx([0.0, b, 0.0], [w, b + lt, h]));
    }
    walls
}

impl Tank {
    /// The tank's origin with `dim` components (0 where the case gives none).
    pub fn origin_at(&self, dim: usize) -> Vec<f64> {
        (0..dim).map(|k| self.origin.get(k).copied().unwrap_or(0.0)).collect()
    }
}

/// The three walls of an open tank (left, right, floor), `layers` particle
/// rows thick at spacing dp, outside its interior; with x periodic, the
/// floor alone.
pub fn tank_walls(t: &Tank, dp: f64, layers: u32, x_periodic: bool) -> Vec<pb::Rect> {
    let lt = layers as f64 * dp;
    let o = t.origin_at(2);
    let (x0, y0) = (o[0], o[1]);
    let floor = pb::Rect { x0, y0: y0 - lt, x1: x0 + t.width, y1: y0, ..Default::default() };
    if x_periodic {
        return vec![floor];
    }
    vec![
        pb::Rect { x0: x0 - lt, y0: y0 - lt, x1: x0, y1: y0 + t.height, ..Default::default() },
        pb::Rect { x0: x0 + t.width, y0: y0 - lt, x1: x0 + t.width + lt, y1: y0 + t.height, ..Default::default() },
        floor,
    ]
}

/// What is allowed but likely not meant, one line each: a wall rectangle
/// thinner than the fluid kernel's support, so that fluid beside it sums over
/// a truncated dummy layer (the wall pushes back less than a full one; a
/// `tank` gets its layers from the support itself).
pub fn warnings(lc: &LoadedCase, d: &pb::FluidDescription) -> Vec<String> {
    let Some(fl) = &lc.case.fluid else { return Vec::new() };
    let support = d.kernel_support;
    fl.walls
        .iter()
        .enumerate()
        .filter_map(|(k, w)| {
            let w = w.rect()?;
            let thick = (w[2] - w[0]).min(w[3] - w[1]);
            (thick < support * (1.0 - 1e-6)).then(|| {
                format!(
                    "{}: fluid.walls[{k}] is {thick:.4} m thick, under the fluid kernel's support {support:.4} m ({:.1} of the {:.1} layers it reaches at dp {}): fluid beside it feels a truncated wall",
                    lc.path.display(),
                    thick / fl.dp,
                    support / fl.dp,
                    fl.dp
                )
            })
        })
        .collect()
}
