//! Plane outlines in the pitch plane: the cap's and the pack's, as the vehicle file gives them.
//!
//! An [`Outline`] is a list of named vertices; with three or more it is a closed simple polygon
//! (edge `i` runs from vertex `i` to vertex `i + 1`, the last back to the first) and has an inside;
//! with one or two it is points only (the report's DIST corner). Signed distance is the distance
//! to the nearest edge, negative inside (crossing-number test, so the polygon need not be
//! convex). For the per-step contact bound the region is also kept as convex parts (the polygon
//! itself when convex, otherwise the triangles of an ear-clipping triangulation), each with its
//! supporting lines: outside a convex part, the distance to it is at least the largest of its
//! supporting lines' values, which are linear in the point.

use super::ModelError;
use nalgebra::Vector2;
use std::sync::Arc;

/// One vertex of an outline as the vehicle file gives it.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutlinePoint {
    /// Name of the vertex (a contact names it).
    pub name: String,
    /// x1, m (body frame for the cap, from the CG; mated body frame for the pack).
    pub x1_m: f64,
    /// z1, m (as `x1_m`).
    pub z1_m: f64,
    /// Name of the edge from this vertex to the next (default: `<name>_edge`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub edge: Option<String>,
}

/// A feature of an outline: a vertex or an edge (by index).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Feature {
    Vertex(usize),
    Edge(usize),
}

/// An outline seen from a disc ([`Outline::near`]).
#[derive(Debug, Clone, Copy)]
pub struct Near<'a> {
    outline: &'a Outline,
    center: Vector2<f64>,
    radius_squared: f64,
    /// The edges that can be the nearest in the disc (bit `i`: edge `i`).
    edges: u64,
    /// Whether the disc is inside the region; `None` when it meets the boundary (or was not
    /// worked out).
    inside: Option<bool>,
}

impl Near<'_> {
    /// [`Outline::signed_distance`] of `p`, bit for bit: for a point in the disc, the least of
    /// the same squared distances over a set of edges that holds the least, with the disc's
    /// side; otherwise (or where the disc meets the boundary) the whole outline's.
    #[inline]
    pub fn signed_distance(&self, p: Vector2<f64>) -> f64 {
        let inside = match self.inside {
            Some(inside) if (p - self.center).norm_squared() <= self.radius_squared => inside,
            _ => return self.outline.signed_distance(p),
        };
        let mut best_squared = f64::INFINITY;
        let mut edges = self.edges;
        while edges != 0 {
            let i = edges.trailing_zeros() as usize;
            edges &= edges - 1;
            let d = self.outline.edge_squared(i, p);
            if d < best_squared {
                best_squared = d;
            }
        }
        let d = best_squared.sqrt();
        if inside {
            -d
        } else {
            d
        }
    }
}

/// What [`Outline::near`] adds to its bounds for the rounding of its distances, m.
const NEAR_MARGIN_M: f64 = 1e-9;

/// The nearest point of an outline's boundary to a query point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Nearest {
    /// Signed distance, m: positive outside, negative inside.
    pub distance_m: f64,
    /// The nearest boundary point.
    pub point: Vector2<f64>,
    /// The feature it lies on (a vertex when it is an edge's end).
    pub feature: Feature,
}

/// A supporting line of a convex part: `normal . p - offset`, positive outside.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Line {
    pub normal: Vector2<f64>,
    pub offset: f64,
}

impl Line {
    #[inline(always)]
    pub fn value(&self, p: Vector2<f64>) -> f64 {
        self.normal.dot(&p) - self.offset
    }
}

/// Point `i` of outline `what`: both coordinates finite lengths within 1000 m (the rule of
/// [`Outline::new`] and [`Outline::assign_moved`]).
fn check_coordinates(what: &str, i: usize, x1_m: f64, z1_m: f64) -> Result<(), ModelError> {
    for (axis, value) in [("x1_m", x1_m), ("z1_m", z1_m)] {
        if !value.is_finite() || value.abs() > 1e3 {
            return Err(ModelError::InvalidValue {
                field: format!("{what}[{i}].{axis}"),
                value,
                rule: "must be a finite length within 1000 m",
            });
        }
    }
    Ok(())
}

/// A validated outline.
#[derive(Debug, Clone, PartialEq)]
pub struct Outline {
    vertices: Vec<Vector2<f64>>,
    /// The names (shared by the outline's translated copies).
    vertex_names: Arc<[String]>,
    edge_names: Arc<[String]>,
    /// Edge `i`: vector from vertex `i` to the next and 1 / its squared length.
    edges: Vec<(Vector2<f64>, f64)>,
    /// Convex parts covering the region, each as its supporting lines (empty for points only).
    parts: Vec<Vec<Line>>,
    /// The convex parts as indices into `vertices`, counter-clockwise (shared by the outline's
    /// translated copies).
    part_vertices: Arc<[Vec<usize>]>,
}

impl Outline {
    /// Validate `points` (named `what` in errors): finite coordinates, distinct names, and for
    /// three or more a simple polygon (no zero-length edge, no two edges crossing).
    pub fn new(what: &str, points: &[OutlinePoint]) -> Result<Self, ModelError> {
        let table = |rule: String| ModelError::InvalidTable {
            table: what.to_string(),
            rule,
        };
        if points.is_empty() {
            return Err(table("needs at least one point".into()));
        }
        for (i, p) in points.iter().enumerate() {
            check_coordinates(what, i, p.x1_m, p.z1_m)?;
            if points[..i].iter().any(|q| q.name == p.name) {
                return Err(table(format!("point name {:?} is used twice", p.name)));
            }
        }
        let vertices: Vec<Vector2<f64>> = points
            .iter()
            .map(|p| Vector2::new(p.x1_m, p.z1_m))
            .collect();
        let n = vertices.len();
        let closed = n >= 3;
        let edges = edges_of(&vertices);
        if closed {
            for (i, (ab, _)) in edges.iter().enumerate() {
                if ab.norm() < 1e-6 {
                    return Err(table(format!(
                        "edge {i} ({} to the next point) is shorter than 1 um",
                        points[i].name
                    )));
                }
            }
            for i in 0..n {
                for j in i + 1..n {
                    let adjacent = j == i + 1 || (i == 0 && j == n - 1);
                    if !adjacent
                        && segments_cross(
                            vertices[i],
                            vertices[(i + 1) % n],
                            vertices[j],
                            vertices[(j + 1) % n],
                        )
                    {
                        return Err(table(format!(
                            "edges from {} and from {} cross: the outline must be a simple \
                             polygon",
                            points[i].name, points[j].name
                        )));
                    }
                }
            }
        }
        // The parts are made of the polygon's own vertices: kept as their indices.
        let part_vertices: Vec<Vec<usize>> = if closed {
            convex_parts(&vertices)
                .iter()
                .map(|part| {
                    part.iter()
                        .map(|p| vertices.iter().position(|v| v == p).unwrap_or(0))
                        .collect()
                })
                .collect()
        } else {
            Vec::new()
        };
        Ok(Self {
            vertex_names: points.iter().map(|p| p.name.clone()).collect(),
            edge_names: points
                .iter()
                .map(|p| p.edge.clone().unwrap_or_else(|| format!("{}_edge", p.name)))
                .collect(),
            parts: parts_of(&vertices, &part_vertices),
            part_vertices: part_vertices.into(),
            vertices,
            edges,
        })
    }

    /// Make this outline the one [`Self::new`] builds from `template`'s points moved to
    /// `vertices` (as many, in order) by a translation, as a dispersed CG moves the body points:
    /// the coordinates are checked as [`Self::new`] checks them (finite, within 1000 m; `what`
    /// names the outline in errors), and the edges and the parts' lines are computed from the
    /// vertices as [`Self::new`] computes them; the polygon is not checked again for crossing
    /// edges nor split again into convex parts (a translation changes neither: the parts are
    /// `template`'s). This outline's buffers are reused: once it has `template`'s shape, nothing
    /// is allocated. Not for a different number of vertices (an error).
    pub fn assign_moved(
        &mut self,
        what: &str,
        template: &Outline,
        vertices: impl IntoIterator<Item = Vector2<f64>>,
    ) -> Result<(), ModelError> {
        self.vertices.clear();
        self.vertices.extend(vertices);
        if self.vertices.len() != template.vertices.len() {
            return Err(ModelError::InvalidTable {
                table: what.to_string(),
                rule: format!(
                    "has {} points where the outline it moves has {}",
                    self.vertices.len(),
                    template.vertices.len()
                ),
            });
        }
        for (i, v) in self.vertices.iter().enumerate() {
            check_coordinates(what, i, v.x, v.y)?;
        }
        if !Arc::ptr_eq(&self.vertex_names, &template.vertex_names) {
            self.vertex_names = template.vertex_names.clone();
        }
        if !Arc::ptr_eq(&self.edge_names, &template.edge_names) {
            self.edge_names = template.edge_names.clone();
        }
        if !Arc::ptr_eq(&self.part_vertices, &template.part_vertices) {
            self.part_vertices = template.part_vertices.clone();
        }
        if template.is_region() {
            edges_into(&self.vertices, &mut self.edges);
        } else {
            self.edges.clear();
        }
        parts_into(&self.vertices, &self.part_vertices, &mut self.parts);
        Ok(())
    }

    /// The vertices, in order.
    pub fn vertices(&self) -> &[Vector2<f64>] {
        &self.vertices
    }

    /// Whether the outline encloses a region (three or more vertices).
    pub fn is_region(&self) -> bool {
        !self.edges.is_empty()
    }

    /// The convex parts' supporting lines (empty for points only).
    pub fn parts(&self) -> &[Vec<Line>] {
        &self.parts
    }

    /// The name of a feature.
    pub fn feature_name(&self, f: Feature) -> &str {
        match f {
            Feature::Vertex(i) => &self.vertex_names[i],
            Feature::Edge(i) => &self.edge_names[i],
        }
    }

    /// The name of vertex `i`.
    pub fn vertex_name(&self, i: usize) -> &str {
        &self.vertex_names[i]
    }

    /// Whether `p` lies inside the region (crossing number; false for points only).
    pub fn contains(&self, p: Vector2<f64>) -> bool {
        let n = self.vertices.len();
        if !self.is_region() {
            return false;
        }
        let mut inside = false;
        let mut j = n - 1;
        for i in 0..n {
            inside ^= crosses(self.vertices[i], self.vertices[j], p);
            j = i;
        }
        inside
    }

    /// The nearest boundary point to `p` and the signed distance (infinite for points only).
    pub fn nearest(&self, p: Vector2<f64>) -> Nearest {
        let mut best = Nearest {
            distance_m: f64::INFINITY,
            point: p,
            feature: Feature::Vertex(0),
        };
        let n = self.vertices.len();
        let mut best_squared = f64::INFINITY;
        for (i, (ab, inv)) in self.edges.iter().enumerate() {
            let a = self.vertices[i];
            let ap = p - a;
            let t = (ap.dot(ab) * inv).clamp(0.0, 1.0);
            let squared = (ap - ab * t).norm_squared();
            if squared < best_squared {
                best_squared = squared;
                best.point = a + ab * t;
                best.feature = if t == 0.0 {
                    Feature::Vertex(i)
                } else if t == 1.0 {
                    Feature::Vertex((i + 1) % n)
                } else {
                    Feature::Edge(i)
                };
            }
        }
        if self.is_region() {
            let d = best_squared.sqrt();
            best.distance_m = if self.contains(p) { -d } else { d };
        }
        best
    }

    /// Signed distance from `p` to the outline, m (positive outside; infinite for points only):
    /// the same value as [`Self::nearest`]'s, without keeping the nearest point and feature. One
    /// pass over the edges gives both the distance and the crossing number of [`Self::contains`]
    /// (the same pairs of vertices, each crossing tested as there).
    #[inline]
    pub fn signed_distance(&self, p: Vector2<f64>) -> f64 {
        let Some(&last) = self.vertices.last().filter(|_| self.is_region()) else {
            return f64::INFINITY;
        };
        let mut best_squared = f64::INFINITY;
        let mut inside = false;
        // `prev` is vertex i - 1 (wrapping): the pair (i, i - 1) is the one `contains` takes,
        // each crossing tested as `crosses` tests it, with the side of `prev` carried over.
        let mut prev = last;
        let mut prev_above = last.y > p.y;
        for (&a, (ab, inv)) in self.vertices.iter().zip(&self.edges) {
            let above = a.y > p.y;
            if above != prev_above && p.x < (prev.x - a.x) * (p.y - a.y) / (prev.y - a.y) + a.x {
                inside = !inside;
            }
            (prev, prev_above) = (a, above);
            let ap = p - a;
            let t = (ap.dot(ab) * inv).clamp(0.0, 1.0);
            let d = (ap - ab * t).norm_squared();
            if d < best_squared {
                best_squared = d;
            }
        }
        let d = best_squared.sqrt();
        if inside {
            -d
        } else {
            d
        }
    }

    /// The squared distance from `p` to edge `i` (the segment from vertex `i` to the next), as
    /// [`Self::signed_distance`] computes it.
    #[inline(always)]
    fn edge_squared(&self, i: usize, p: Vector2<f64>) -> f64 {
        let (ab, inv) = self.edges[i];
        let ap = p - self.vertices[i];
        let t = (ap.dot(&ab) * inv).clamp(0.0, 1.0);
        (ap - ab * t).norm_squared()
    }

    /// The outline as seen from the disc of `radius_m` about `center`: the edges that can hold
    /// the nearest boundary point of a point in the disc and, when the disc does not meet the
    /// boundary, whether it lies inside. [`Near::signed_distance`] then costs those edges only.
    pub fn near(&self, center: Vector2<f64>, radius_m: f64) -> Near<'_> {
        let mut near = Near {
            outline: self,
            center,
            radius_squared: radius_m * radius_m,
            edges: 0,
            inside: None,
        };
        let n = self.edges.len();
        if n == 0 || n > 64 || !radius_m.is_finite() || radius_m < 0.0 {
            return near;
        }
        let mut distances = [0.0f64; 64];
        let mut least = f64::INFINITY;
        for (i, d) in distances.iter_mut().enumerate().take(n) {
            *d = self.edge_squared(i, center).sqrt();
            least = least.min(*d);
        }
        // The distance to a set moves no faster than the point: over the disc an edge is at
        // least its distance from the centre less the radius, and the nearest at the centre is
        // at most its distance plus the radius. An edge farther than `least + 2 radius` from the
        // centre is never the nearest in the disc; the margin covers the rounding of the
        // distances (coordinates within 1000 m: some 1e-13 m).
        let keep = least + 2.0 * radius_m + NEAR_MARGIN_M;
        for (i, &d) in distances.iter().enumerate().take(n) {
            if d <= keep {
                near.edges |= 1u64 << i;
            }
        }
        // A disc that does not meet the boundary is all inside or all outside.
        if least > radius_m + NEAR_MARGIN_M {
            near.inside = Some(self.contains(center));
        }
        near
    }

    /// The gradient of [`Self::signed_distance`] at `p` (a unit vector pointing out of the
    /// region), or `None` on the boundary or for points only.
    pub fn gradient(&self, p: Vector2<f64>) -> Option<Vector2<f64>> {
        let n = self.nearest(p);
        (n.distance_m != 0.0 && n.distance_m.is_finite()).then(|| (p - n.point) / n.distance_m)
    }

    /// The outward unit normal of the boundary at feature `f`, seen from `p` (outside): an
    /// edge's normal, or at a vertex the direction from it to `p`.
    pub fn outward_normal(&self, f: Feature, p: Vector2<f64>) -> Vector2<f64> {
        match f {
            Feature::Edge(i) => {
                let (ab, _) = self.edges[i];
                let normal = Vector2::new(ab.y, -ab.x).normalize();
                // Orientation-free: the side of the edge `p` is on, flipped when `p` is inside.
                let a = self.vertices[i];
                let side = if normal.dot(&(p - a)) >= 0.0 {
                    1.0
                } else {
                    -1.0
                };
                let inside = if self.contains(p) { -1.0 } else { 1.0 };
                normal * side * inside
            }
            Feature::Vertex(i) => {
                let d = p - self.vertices[i];
                let norm = d.norm();
                if norm > 0.0 {
                    let inside = if self.contains(p) { -1.0 } else { 1.0 };
                    d / norm * inside
                } else {
                    Vector2::zeros()
                }
            }
        }
    }

    /// A lower bound of the distance from `p` to the region, from the convex parts'
    /// supporting lines: the smallest over the parts of the largest line value. Exact in an
    /// edge's region of a convex part, smaller elsewhere; negative only inside a part's lines.
    pub fn line_bound(&self, p: Vector2<f64>) -> f64 {
        self.parts
            .iter()
            .map(|lines| {
                lines
                    .iter()
                    .fold(f64::NEG_INFINITY, |m, l| m.max(l.value(p)))
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// A lower bound of the distance to the region over the segment from `a` to `b` (and over
    /// any path within `sag` of it, less `sag`): [`Self::line_bound`] with each line taken at the
    /// smaller of its values at the ends, since a line's value is linear along the segment. A
    /// lower bound wherever it is positive, and everywhere for a convex outline (one part, whose
    /// largest line value is the signed distance inside).
    ///
    /// A part whose running value already reaches the smallest so far is left at once (its
    /// value can only grow): the same value, for finite points.
    #[inline]
    pub fn segment_bound(&self, a: Vector2<f64>, b: Vector2<f64>) -> f64 {
        let mut segment = f64::INFINITY;
        for lines in &self.parts {
            let mut s = f64::NEG_INFINITY;
            for l in lines {
                let (va, vb) = (l.value(a), l.value(b));
                let low = if va < vb { va } else { vb };
                if low > s {
                    s = low;
                    if s >= segment {
                        break;
                    }
                }
            }
            if s < segment {
                segment = s;
            }
        }
        segment
    }

    /// [`Self::segment_bound`] from `a` to `b` and [`Self::line_bound`] at `b`, in one pass over
    /// the lines (the same values as the two calls, for finite points), and the index in its
    /// part of the line with the largest value at `b` in the last part (for a convex outline,
    /// the line whose value is the line bound at `b`).
    #[inline]
    pub fn segment_and_end_bounds(&self, a: Vector2<f64>, b: Vector2<f64>) -> (f64, f64, usize) {
        let (mut segment, mut end, mut best) = (f64::INFINITY, f64::INFINITY, 0);
        for lines in &self.parts {
            let (mut s, mut e) = (f64::NEG_INFINITY, f64::NEG_INFINITY);
            best = 0;
            for (i, l) in lines.iter().enumerate() {
                let (va, vb) = (l.value(a), l.value(b));
                let low = if va < vb { va } else { vb };
                if low > s {
                    s = low;
                }
                if vb > e {
                    e = vb;
                    best = i;
                }
                // Neither value of this part can come below the smallest so far any more.
                if s >= segment && e >= end {
                    break;
                }
            }
            if s < segment {
                segment = s;
            }
            if e < end {
                end = e;
            }
        }
        (segment, end, best)
    }

    /// A supporting line of a convex region through the nearest boundary point to `p`: the unit
    /// normal `u` of the signed distance's gradient there, the nearest point `q`, so that the
    /// signed distance is at least `u . (x - q)` everywhere, with equality at `p`, and the signed
    /// distance `d` of `p` itself. `None` for a region that is not convex, for points only, on
    /// the boundary, and inside at a vertex.
    pub fn supporting_line_at(&self, p: Vector2<f64>) -> Option<(Vector2<f64>, Vector2<f64>, f64)> {
        if !self.is_convex() {
            return None;
        }
        let nearest = self.nearest(p);
        let d = nearest.distance_m;
        let edge = matches!(nearest.feature, Feature::Edge(_));
        if d == 0.0 || !d.is_finite() || (d < 0.0 && !edge) {
            return None;
        }
        Some(((p - nearest.point) / d, nearest.point, d))
    }

    /// For convex part `part` (an index into [`Self::parts`]), a supporting line through its
    /// nearest point to `p`: the unit normal `u` and the point `q`, so that the distance from any
    /// point `x` to that part is at least `u . (x - q)`. `None` when `p` is inside the part or
    /// on its boundary.
    pub fn part_support(
        &self,
        part: usize,
        p: Vector2<f64>,
    ) -> Option<(Vector2<f64>, Vector2<f64>)> {
        if self.parts[part].iter().all(|l| l.value(p) <= 0.0) {
            return None;
        }
        let corners = &self.part_vertices[part];
        let mut best = (f64::INFINITY, p);
        for (k, &i) in corners.iter().enumerate() {
            let a = self.vertices[i];
            let ab = self.vertices[corners[(k + 1) % corners.len()]] - a;
            let t = ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
            let q = a + ab * t;
            let squared = (p - q).norm_squared();
            if squared < best.0 {
                best = (squared, q);
            }
        }
        let d = best.0.sqrt();
        (d > 0.0 && d.is_finite()).then(|| ((p - best.1) / d, best.1))
    }

    /// Whether the region is convex (one convex part).
    pub fn is_convex(&self) -> bool {
        self.parts.len() == 1
    }

    /// The largest distance of a vertex from `origin`, m.
    pub fn radius_from(&self, origin: Vector2<f64>) -> f64 {
        self.vertices
            .iter()
            .map(|v| (v - origin).norm())
            .fold(0.0, f64::max)
    }
}

/// Edge `i` of a closed polygon (three or more vertices; none otherwise): the vector from vertex
/// `i` to the next and 1 / its squared length.
fn edges_of(vertices: &[Vector2<f64>]) -> Vec<(Vector2<f64>, f64)> {
    let mut edges = Vec::new();
    edges_into(vertices, &mut edges);
    edges
}

/// [`edges_of`] into `edges` (its allocation reused).
fn edges_into(vertices: &[Vector2<f64>], edges: &mut Vec<(Vector2<f64>, f64)>) {
    edges.clear();
    let n = vertices.len();
    if n < 3 {
        return;
    }
    edges.extend((0..n).map(|i| {
        let ab = vertices[(i + 1) % n] - vertices[i];
        (ab, 1.0 / ab.norm_squared())
    }));
}

/// The supporting lines of each convex part, given by vertex indices.
fn parts_of(vertices: &[Vector2<f64>], parts: &[Vec<usize>]) -> Vec<Vec<Line>> {
    let mut lines = Vec::new();
    parts_into(vertices, parts, &mut lines);
    lines
}

/// [`parts_of`] into `lines` (its allocations reused when it has as many parts).
fn parts_into(vertices: &[Vector2<f64>], parts: &[Vec<usize>], lines: &mut Vec<Vec<Line>>) {
    lines.resize_with(parts.len(), Vec::new);
    for (part, lines) in parts.iter().zip(lines.iter_mut()) {
        lines.clear();
        let v = |k: usize| vertices[part[k % part.len()]];
        lines.extend((0..part.len()).map(|k| supporting_line(v(k), v(k + 1))));
    }
}

/// Whether the edge between `a` and `b` crosses the ray from `p` along +x (one step of the
/// crossing-number test).
#[inline(always)]
fn crosses(a: Vector2<f64>, b: Vector2<f64>, p: Vector2<f64>) -> bool {
    (a.y > p.y) != (b.y > p.y) && p.x < (b.x - a.x) * (p.y - a.y) / (b.y - a.y) + a.x
}

/// Twice the signed area of triangle (a, b, c): positive when counter-clockwise.
fn cross(a: Vector2<f64>, b: Vector2<f64>, c: Vector2<f64>) -> f64 {
    (b - a).perp(&(c - a))
}

/// Whether segments ab and cd cross or touch.
fn segments_cross(a: Vector2<f64>, b: Vector2<f64>, c: Vector2<f64>, d: Vector2<f64>) -> bool {
    let (d1, d2) = (cross(c, d, a), cross(c, d, b));
    let (d3, d4) = (cross(a, b, c), cross(a, b, d));
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    let on = |p: Vector2<f64>, q: Vector2<f64>, r: Vector2<f64>, c: f64| {
        c == 0.0
            && r.x >= p.x.min(q.x)
            && r.x <= p.x.max(q.x)
            && r.y >= p.y.min(q.y)
            && r.y <= p.y.max(q.y)
    };
    on(c, d, a, d1) || on(c, d, b, d2) || on(a, b, c, d3) || on(a, b, d, d4)
}

/// Twice the signed area of a polygon.
fn signed_area2(v: &[Vector2<f64>]) -> f64 {
    (0..v.len()).map(|i| v[i].perp(&v[(i + 1) % v.len()])).sum()
}

/// The polygon as convex pieces: itself when convex, otherwise ear-clipping triangles.
fn convex_parts(v: &[Vector2<f64>]) -> Vec<Vec<Vector2<f64>>> {
    let ccw: Vec<Vector2<f64>> = if signed_area2(v) >= 0.0 {
        v.to_vec()
    } else {
        v.iter().rev().copied().collect()
    };
    let n = ccw.len();
    if (0..n).all(|i| cross(ccw[i], ccw[(i + 1) % n], ccw[(i + 2) % n]) >= 0.0) {
        return vec![ccw];
    }
    let mut idx: Vec<usize> = (0..n).collect();
    let mut out = Vec::new();
    while idx.len() > 3 {
        let m = idx.len();
        let ear = (0..m).find(|&k| {
            let (a, b, c) = (
                ccw[idx[(k + m - 1) % m]],
                ccw[idx[k]],
                ccw[idx[(k + 1) % m]],
            );
            cross(a, b, c) > 0.0
                && idx.iter().all(|&j| {
                    let p = ccw[j];
                    p == a
                        || p == b
                        || p == c
                        || !(cross(a, b, p) >= 0.0
                            && cross(b, c, p) >= 0.0
                            && cross(c, a, p) >= 0.0)
                })
        });
        // A simple polygon always has an ear; fall back to the next vertex on rounding.
        let k = ear.unwrap_or(0);
        out.push(vec![
            ccw[idx[(k + m - 1) % m]],
            ccw[idx[k]],
            ccw[idx[(k + 1) % m]],
        ]);
        idx.remove(k);
    }
    out.push(idx.iter().map(|&i| ccw[i]).collect());
    merge_convex(out)
}

/// Merge neighbouring convex pieces (sharing an edge) while the union stays convex
/// (Hertel-Mehlhorn): fewer pieces, fewer supporting lines to bound against.
fn merge_convex(mut parts: Vec<Vec<Vector2<f64>>>) -> Vec<Vec<Vector2<f64>>> {
    let convex = |v: &[Vector2<f64>]| {
        let n = v.len();
        (0..n).all(|i| cross(v[i], v[(i + 1) % n], v[(i + 2) % n]) >= 0.0)
    };
    'again: loop {
        for i in 0..parts.len() {
            for j in 0..parts.len() {
                if i == j {
                    continue;
                }
                let (a, b) = (&parts[i], &parts[j]);
                // An edge p -> q of `a` that `b` has as q -> p.
                for k in 0..a.len() {
                    let (p, q) = (a[k], a[(k + 1) % a.len()]);
                    let Some(m) = (0..b.len()).find(|&m| b[m] == q && b[(m + 1) % b.len()] == p)
                    else {
                        continue;
                    };
                    // a from q round to p, then b from p round to q (both ends shared).
                    let mut union: Vec<Vector2<f64>> =
                        (1..=a.len()).map(|t| a[(k + t) % a.len()]).collect();
                    union.extend((1..b.len() - 1).map(|t| b[(m + 1 + t) % b.len()]));
                    if convex(&union) {
                        let (hi, lo) = (i.max(j), i.min(j));
                        parts.swap_remove(hi);
                        parts[lo] = union;
                        continue 'again;
                    }
                }
            }
        }
        return parts;
    }
}

/// The supporting line (outward normal) of the edge from `a` to `b` of a counter-clockwise
/// convex polygon.
#[inline]
fn supporting_line(a: Vector2<f64>, b: Vector2<f64>) -> Line {
    let ab = b - a;
    let normal = Vector2::new(ab.y, -ab.x).normalize();
    Line {
        normal,
        offset: normal.dot(&a),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn outline(points: &[(&str, f64, f64)]) -> Outline {
        let pts: Vec<OutlinePoint> = points
            .iter()
            .map(|&(name, x, z)| OutlinePoint {
                name: name.into(),
                x1_m: x,
                z1_m: z,
                edge: Some(format!("{name}_to_next")),
            })
            .collect();
        Outline::new("test", &pts).unwrap()
    }

    /// A "U": the notch from (1, 1) to (2, 3) is outside.
    fn u_outline() -> Outline {
        outline(&[
            ("a", 0.0, 0.0),
            ("b", 3.0, 0.0),
            ("c", 3.0, 3.0),
            ("d", 2.0, 3.0),
            ("e", 2.0, 1.0),
            ("f", 1.0, 1.0),
            ("g", 1.0, 3.0),
            ("h", 0.0, 3.0),
        ])
    }

    #[test]
    fn square_distances_inside_and_outside_with_features() {
        // Clockwise on purpose: orientation must not matter.
        let s = outline(&[
            ("a", 0.0, 0.0),
            ("b", 0.0, 2.0),
            ("c", 2.0, 2.0),
            ("d", 2.0, 0.0),
        ]);
        let n = s.nearest(Vector2::new(1.0, 0.5));
        assert!((n.distance_m + 0.5).abs() < 1e-15 && s.contains(Vector2::new(1.0, 0.5)));
        assert_eq!(s.feature_name(n.feature), "d_to_next");
        let n = s.nearest(Vector2::new(3.0, 3.0));
        assert!((n.distance_m - 2f64.sqrt()).abs() < 1e-15);
        assert_eq!(n.feature, Feature::Vertex(2));
        assert_eq!(s.feature_name(n.feature), "c");
        let g = s.gradient(Vector2::new(1.0, 2.5)).unwrap();
        assert!((g - Vector2::new(0.0, 1.0)).norm() < 1e-15);
        let g = s.gradient(Vector2::new(1.0, 1.9)).unwrap();
        assert!((g - Vector2::new(0.0, 1.0)).norm() < 1e-12, "{g:?}");
        assert_eq!(s.parts().len(), 1);
        assert!((s.line_bound(Vector2::new(3.0, 3.0)) - 1.0).abs() < 1e-15);
    }

    #[test]
    fn near_gives_the_whole_outlines_signed_distance_bit_for_bit() {
        // A "U" (not convex) and discs of every size about points inside, outside and across
        // its boundary; points in and beyond each disc.
        let u = u_outline();
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let (mut local, mut kept) = (0, 0);
        for _ in 0..4000 {
            let c = Vector2::new(next() * 5.0 - 1.0, next() * 5.0 - 1.0);
            let r = [1e-4, 0.01, 0.1, 0.5, 2.0][(next() * 5.0) as usize];
            let near = u.near(c, r);
            if near.inside.is_some() {
                local += 1;
                kept += near.edges.count_ones() as usize;
            }
            for _ in 0..8 {
                let angle = next() * std::f64::consts::TAU;
                let p = c + Vector2::new(angle.cos(), angle.sin()) * (r * next() * 1.2);
                let (a, b) = (near.signed_distance(p), u.signed_distance(p));
                assert_eq!(
                    a.to_bits(),
                    b.to_bits(),
                    "disc {c:?} r {r}: at {p:?} {a} != {b}"
                );
            }
        }
        // The discs clear of the boundary take the short path, with half the edges or fewer on
        // average (of 8).
        assert!(
            local > 1000 && kept <= local * 4,
            "{local} local discs, {kept} edges kept"
        );
    }

    #[test]
    fn non_convex_outline_is_split_and_bounded_below() {
        let u = u_outline();
        // Merged into convex pieces: the U is three (two legs and the bottom), at most four.
        assert!(
            u.parts().len() > 1 && u.parts().len() <= 4,
            "{}",
            u.parts().len()
        );
        let notch = Vector2::new(1.5, 2.0);
        assert!(!u.contains(notch));
        assert!((u.signed_distance(notch) - 0.5).abs() < 1e-15);
        assert!(u.contains(Vector2::new(0.5, 2.0)));
        assert!((u.signed_distance(Vector2::new(0.5, 2.0)) + 0.5).abs() < 1e-15);
        // The line bound never exceeds the true distance outside.
        for k in 0..400 {
            let p = Vector2::new(
                -1.0 + 5.0 * (k % 20) as f64 / 19.0,
                -1.0 + 5.0 * (k / 20) as f64 / 19.0,
            );
            let d = u.signed_distance(p);
            if d > 0.0 {
                assert!(
                    u.line_bound(p) <= d + 1e-12,
                    "{p:?}: {} > {d}",
                    u.line_bound(p)
                );
            } else {
                assert!(u.line_bound(p) <= 1e-12, "{p:?}");
            }
        }
    }

    #[test]
    fn points_only_and_invalid_outlines() {
        let p = outline(&[("corner", 1.0, 1.0)]);
        assert!(!p.is_region() && p.signed_distance(Vector2::zeros()).is_infinite());
        let bow = [
            ("a", 0.0, 0.0),
            ("b", 1.0, 1.0),
            ("c", 1.0, 0.0),
            ("d", 0.0, 1.0),
        ];
        let pts: Vec<OutlinePoint> = bow
            .iter()
            .map(|&(name, x, z)| OutlinePoint {
                name: name.into(),
                x1_m: x,
                z1_m: z,
                edge: None,
            })
            .collect();
        let e = Outline::new("cap_outline", &pts).unwrap_err().to_string();
        assert!(
            e.contains("cap_outline") && e.contains("simple polygon"),
            "{e}"
        );
        let mut twice = pts.clone();
        twice[1].name = "a".into();
        assert!(Outline::new("x", &twice)
            .unwrap_err()
            .to_string()
            .contains("twice"));
        let mut far = pts;
        far[0].x1_m = f64::NAN;
        assert!(Outline::new("x", &far)
            .unwrap_err()
            .to_string()
            .contains("x[0].x1_m"));
    }
}
