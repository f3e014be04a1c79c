//! Routes along the street grid: polylines through intersections, moved into a lane and with
//! rounded corners, parametrised by arc length.
//!
//! Headings follow [`crate::camera::Pose::from_yaw_pitch_roll`]'s yaw: `ψ = 0` drives north
//! (+Z), `ψ = π/2` east (+X); the right-hand side of heading `ψ` is `(cos ψ, −sin ψ)` in
//! `(x, z)`. A positive turn (`ψ` increasing) is a right turn.

use crate::rng::Rng;
use glam::DVec2;

/// Street centrelines: north–south streets at `x = xs[i]`, east–west streets at `z = zs[j]`.
#[derive(Debug, Clone, PartialEq)]
pub struct StreetGrid {
    /// X of each north–south street (ascending).
    pub xs: Vec<f64>,
    /// Z of each east–west street (ascending).
    pub zs: Vec<f64>,
    /// Full road width, kerb to kerb (m).
    pub road_width: f64,
}

/// One piece of a route.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Piece {
    /// Straight from `a` to `b`.
    Line { a: DVec2, b: DVec2 },
    /// Circular arc around `centre`: points `centre + r·(sin φ, cos φ)` for `φ` from `start`
    /// over `sweep` (positive sweep = right turn).
    Arc { centre: DVec2, radius: f64, start: f64, sweep: f64 },
}

impl Piece {
    fn length(&self) -> f64 {
        match *self {
            Piece::Line { a, b } => a.distance(b),
            Piece::Arc { radius, sweep, .. } => radius * sweep.abs(),
        }
    }

    /// Position, heading and signed curvature (1/m, positive turning right) at distance `s`.
    fn at(&self, s: f64) -> (DVec2, f64, f64) {
        match *self {
            Piece::Line { a, b } => {
                let d = (b - a) / self.length();
                (a + d * s, d.x.atan2(d.y), 0.0)
            }
            Piece::Arc { centre, radius, start, sweep } => {
                let phi = start + sweep.signum() * s / radius;
                let p = centre + DVec2::new(phi.sin(), phi.cos()) * radius;
                let heading = phi + sweep.signum() * std::f64::consts::FRAC_PI_2;
                (p, heading, sweep.signum() / radius)
            }
        }
    }
}

/// A corner of a route.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Junction {
    /// Arc length where the vehicle reaches the intersection's centre line (m).
    pub s: f64,
    /// Arc length where the corner's arc begins (equal to `s` when going straight).
    pub arc_start: f64,
    /// Arc length where it ends.
    pub arc_end: f64,
    /// Turn radius (m); infinite when going straight.
    pub radius: f64,
}

/// A drivable path with cumulative arc length.
#[derive(Debug, Clone, PartialEq)]
pub struct Route {
    pieces: Vec<Piece>,
    ends: Vec<f64>,
    closed: bool,
    /// Corners and straight crossings, in order along the route.
    pub junctions: Vec<Junction>,
}

/// A position on a route.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoutePoint {
    /// Ground position `(x, z)` (m).
    pub pos: DVec2,
    /// Heading `ψ` (rad).
    pub heading: f64,
    /// Signed curvature (1/m, positive turning right).
    pub curvature: f64,
}

fn right_of(d: DVec2) -> DVec2 {
    DVec2::new(d.y, -d.x)
}

impl Route {
    /// A route through `nodes` moved `lane` metres to the right of travel and with corners
    /// rounded to radius `radius` (shrunk where the legs are too short). A closed route also
    /// joins the last node to the first. Needs at least two distinct nodes.
    pub fn through(nodes: &[DVec2], closed: bool, lane: f64, radius: f64) -> Self {
        let n = nodes.len();
        let dir = |k: usize| (nodes[(k + 1) % n] - nodes[k]).normalize();
        // Lane-offset vertices: a miter at every corner keeps both legs `lane` to the right.
        let offset: Vec<DVec2> = (0..n)
            .map(|k| {
                let has_in = closed || k > 0;
                let has_out = closed || k + 1 < n;
                let nin = has_in.then(|| right_of(dir((k + n - 1) % n)));
                let nout = has_out.then(|| right_of(dir(k)));
                let m = match (nin, nout) {
                    (Some(a), Some(b)) => (a + b) / (1.0 + a.dot(b)),
                    (Some(a), None) | (None, Some(a)) => a,
                    (None, None) => DVec2::ZERO,
                };
                nodes[k] + m * lane
            })
            .collect();
        let mut pieces = Vec::new();
        let mut junctions = Vec::new();
        let mut s = 0.0;
        let mut cursor = if closed { None } else { Some(offset[0]) };
        let corner_count = if closed { n } else { n.saturating_sub(2) };
        // Corner k sits at vertex `first + k`.
        let first = if closed { 0 } else { 1 };
        let mut fillets = Vec::with_capacity(corner_count);
        for c in 0..corner_count {
            let k = first + c;
            let (v, a, b) = (offset[k % n], dir((k + n - 1) % n), dir(k % n));
            let cross = a.x * b.y - a.y * b.x;
            let turn = (-cross).atan2(a.dot(b)); // positive = right turn (heading increases)
            let len_in = offset[k % n].distance(offset[(k + n - 1) % n]);
            let len_out = offset[(k + 1) % n].distance(offset[k % n]);
            let tan_half = (turn.abs() * 0.5).tan();
            let r = if tan_half > 1e-9 { radius.min(0.45 * len_in.min(len_out) / tan_half) } else { f64::INFINITY };
            let l = if tan_half > 1e-9 { r * tan_half } else { 0.0 };
            fillets.push((v, a, b, turn, r, l));
        }
        if closed {
            let (v, _, b, _, _, l) = fillets[0];
            cursor = Some(v + b * l);
        }
        let order: Vec<usize> =
            if closed { (1..=corner_count).map(|c| c % corner_count).collect() } else { (0..corner_count).collect() };
        for &c in &order {
            let (v, a, b, turn, r, l) = fillets[c];
            let from = cursor.expect("route cursor");
            let t1 = v - a * l;
            if from.distance(t1) > 1e-9 {
                pieces.push(Piece::Line { a: from, b: t1 });
                s += from.distance(t1);
            }
            if l > 0.0 {
                let side = right_of(a) * turn.signum();
                let centre = t1 + side * r;
                let rel = t1 - centre;
                let start = rel.x.atan2(rel.y);
                let arc = Piece::Arc { centre, radius: r, start, sweep: turn };
                junctions.push(Junction {
                    s: s + arc.length() * 0.5,
                    arc_start: s,
                    arc_end: s + arc.length(),
                    radius: r,
                });
                s += arc.length();
                pieces.push(arc);
                cursor = Some(v + b * l);
            } else {
                junctions.push(Junction { s, arc_start: s, arc_end: s, radius: f64::INFINITY });
                cursor = Some(t1);
            }
        }
        if !closed {
            let from = cursor.expect("route cursor");
            pieces.push(Piece::Line { a: from, b: offset[n - 1] });
        }
        let mut ends = Vec::with_capacity(pieces.len());
        let mut acc = 0.0;
        for p in &pieces {
            acc += p.length();
            ends.push(acc);
        }
        Self { pieces, ends, closed, junctions }
    }

    /// Total length (m).
    pub fn length(&self) -> f64 {
        self.ends.last().copied().unwrap_or(0.0)
    }

    /// The point at arc length `s` (wrapped on closed routes, clamped on open ones).
    pub fn at(&self, s: f64) -> RoutePoint {
        let total = self.length();
        let s = if self.closed { s.rem_euclid(total) } else { s.clamp(0.0, total) };
        let i = self.ends.partition_point(|&e| e < s).min(self.pieces.len() - 1);
        let start = if i == 0 { 0.0 } else { self.ends[i - 1] };
        let (pos, heading, curvature) = self.pieces[i].at(s - start);
        RoutePoint { pos, heading, curvature }
    }
}

impl StreetGrid {
    /// Centre of intersection `(i, j)`.
    pub fn node(&self, i: usize, j: usize) -> DVec2 {
        DVec2::new(self.xs[i], self.zs[j])
    }

    /// A random walk through intersections, never turning back, until the path is at least
    /// `min_length` long; starts at a random intersection in a random direction.
    pub fn random_walk(&self, rng: &mut Rng, min_length: f64) -> Vec<DVec2> {
        let (nx, nz) = (self.xs.len() as i64, self.zs.len() as i64);
        let mut at = (rng.below(nx as usize) as i64, rng.below(nz as usize) as i64);
        let dirs = [(1i64, 0i64), (-1, 0), (0, 1), (0, -1)];
        let inside = |p: (i64, i64)| p.0 >= 0 && p.0 < nx && p.1 >= 0 && p.1 < nz;
        let mut heading = *rng.pick(&dirs);
        if !inside((at.0 + heading.0, at.1 + heading.1)) {
            heading = (-heading.0, -heading.1);
        }
        let mut nodes = vec![self.node(at.0 as usize, at.1 as usize)];
        let mut length = 0.0;
        while length < min_length {
            // Go straight more often than turning, as traffic does.
            let options: Vec<(i64, i64)> = dirs
                .iter()
                .copied()
                .filter(|d| *d != (-heading.0, -heading.1) && inside((at.0 + d.0, at.1 + d.1)))
                .collect();
            let straight = options.contains(&heading) && rng.chance(0.5);
            heading = if straight { heading } else { *rng.pick(&options) };
            at = (at.0 + heading.0, at.1 + heading.1);
            let next = self.node(at.0 as usize, at.1 as usize);
            length += next.distance(*nodes.last().expect("walk has a start"));
            nodes.push(next);
        }
        // Straight-through nodes stay in the list as zero-angle corners: they mark the
        // crossings where a driver may stop.
        nodes
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square() -> Vec<DVec2> {
        vec![DVec2::new(0.0, 0.0), DVec2::new(0.0, 50.0), DVec2::new(50.0, 50.0), DVec2::new(50.0, 0.0)]
    }

    #[test]
    fn closed_clockwise_loop_turns_right_in_its_lane() {
        let r = Route::through(&square(), true, 2.0, 5.0);
        // Driving north on x = 0 with the lane 2 m to the right (east).
        let p = r.at(10.0);
        assert!((p.pos.x - 2.0).abs() < 1e-9 && p.heading.abs() < 1e-9, "{p:?}");
        assert_eq!(r.junctions.len(), 4);
        let j = r.junctions[0];
        let mid = r.at(j.s);
        assert!(mid.curvature > 0.0);
        // Inner square side 46 m minus two fillet tangents, plus four quarter circles.
        let expect = 4.0 * (46.0 - 10.0) + 2.0 * std::f64::consts::PI * 5.0;
        assert!((r.length() - expect).abs() < 1e-6, "{} {expect}", r.length());
        // Wraps around.
        assert!((r.at(r.length() + 10.0).pos - p.pos).length() < 1e-9);
    }

    #[test]
    fn open_route_is_continuous() {
        let nodes = vec![DVec2::new(0.0, 0.0), DVec2::new(0.0, 40.0), DVec2::new(-40.0, 40.0), DVec2::new(-40.0, 80.0)];
        let r = Route::through(&nodes, false, 1.5, 6.0);
        let mut prev = r.at(0.0);
        let mut s = 0.1;
        while s < r.length() {
            let p = r.at(s);
            assert!((p.pos - prev.pos).length() < 0.1 + 1e-9, "jump at {s}");
            prev = p;
            s += 0.1;
        }
        // Left turn first: negative curvature.
        assert!(r.at(r.junctions[0].s).curvature < 0.0);
    }

    #[test]
    fn random_walk_never_reverses() {
        let g = StreetGrid { xs: vec![0.0, 50.0, 100.0], zs: vec![0.0, 60.0], road_width: 12.0 };
        let mut rng = Rng::new(9);
        let w = g.random_walk(&mut rng, 1000.0);
        for k in 2..w.len() {
            assert!(w[k] != w[k - 2], "U-turn at {k}");
        }
    }
}
