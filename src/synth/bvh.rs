//! The acceleration structure: a bounding-volume hierarchy over the primitives' world boxes.
//!
//! Each node holds the axis-aligned box of the primitives below it; leaves list at most
//! [`MAX_LEAF`] primitives. The tree is built top-down by the **surface-area heuristic** over
//! binned centroids (Wald 2007): for a random ray meeting a convex box `B`, the chance that it
//! also meets a convex `C ⊂ B` is `A(C)/A(B)` (Cauchy–Crofton, `A` the surface area), so
//! splitting a node of `n` primitives into `L` and `R` costs about
//! `C_trav + (A(L)·n_L + A(R)·n_R) / A(B)` primitive tests against `n` for a leaf; the split
//! of least cost over [`BINS`]` − 1` planes per axis is taken when it beats the leaf.
//!
//! Queries walk the tree depth first with the nearer child first, pruning nodes the ray enters
//! past the best hit so far (the slab test gives the entry `t`). Rooms (tall, small, full of
//! furniture), forests and streets all suit it, unlike the 2D column grid it replaced, whose
//! columns held a room's whole height.
//!
//! Boxes are widened by [`PAD`] so that rounding in the slab test can never drop a hit the
//! primitive's own intersection finds: every hit a primitive reports lies inside its padded
//! box, so a query returns exactly what testing every primitive would (tested against brute
//! force in the module's tests).

use super::primitive::Ray;
use glam::DVec3;

/// Primitives per leaf at most (unless they cannot be separated): a leaf test of a few
/// primitives costs about as much as the node tests that would split it further.
const MAX_LEAF: usize = 4;
/// Centroid bins per axis of the surface-area heuristic: 16 finds splits within a few percent
/// of the exhaustive sweep's cost (Wald 2007) at a fraction of the build time.
const BINS: usize = 16;
/// Cost of visiting a node (two slab tests) in units of one primitive test.
const TRAVERSAL_COST: f64 = 1.0;
/// Tree depth at most: the traversal stack holds one pending node per level, and beyond this
/// (never reached by worlds' primitive counts, since SAH splits shrink nodes geometrically)
/// nodes become leaves.
const MAX_DEPTH: usize = 60;
/// Widening of every box (m): far above the rounding of coordinates up to 10 km (≈ 2e-12 m)
/// and far below any modelled size, so the padded box surely holds every reported hit.
const PAD: f64 = 1e-6;

/// An axis-aligned box `[lo, hi]` (world frame, m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    /// Lowest corner.
    pub lo: DVec3,
    /// Highest corner.
    pub hi: DVec3,
}

impl Aabb {
    /// The empty box (the identity of [`Aabb::union`]).
    pub const EMPTY: Aabb = Aabb { lo: DVec3::splat(f64::INFINITY), hi: DVec3::splat(f64::NEG_INFINITY) };

    /// The smallest box holding both.
    pub fn union(self, other: Aabb) -> Aabb {
        Aabb { lo: self.lo.min(other.lo), hi: self.hi.max(other.hi) }
    }

    /// The centre.
    fn centre(&self) -> DVec3 {
        (self.lo + self.hi) * 0.5
    }

    /// Surface area `2(xy + yz + zx)` (0 for an empty box).
    fn area(&self) -> f64 {
        let e = (self.hi - self.lo).max(DVec3::ZERO);
        2.0 * (e.x * e.y + e.y * e.z + e.z * e.x)
    }

    /// Where the ray enters the box within `[t_min, t_max]`, if it meets it there (slab test;
    /// `0·∞ = NaN` from a ray in a face's plane is ignored by `min`/`max`, keeping the slab open).
    fn entry(&self, ray: &Ray, t_min: f64, t_max: f64) -> Option<f64> {
        let a = (self.lo - ray.origin) * ray.inv_dir;
        let b = (self.hi - ray.origin) * ray.inv_dir;
        let t0 = a.min(b).max_element().max(t_min);
        let t1 = a.max(b).min_element().min(t_max);
        (t0 <= t1).then_some(t0)
    }
}

#[derive(Debug, Clone, Copy)]
struct Node {
    bounds: Aabb,
    /// Leaf: first entry of [`Bvh::items`]; inner: index of the right child (the left one
    /// follows its parent).
    index: u32,
    /// Items in a leaf, 0 for an inner node.
    count: u32,
}

/// A hierarchy over items `0..n` (indices into the caller's primitive list).
#[derive(Debug, Clone, Default)]
pub struct Bvh {
    nodes: Vec<Node>,
    items: Vec<u32>,
}

/// Working record of one item during the build.
#[derive(Debug, Clone, Copy)]
struct Entry {
    item: u32,
    bounds: Aabb,
    centre: DVec3,
}

impl Bvh {
    /// The hierarchy over `boxes` (item `i` has box `boxes[i]`); deterministic.
    pub fn new(boxes: &[Aabb]) -> Self {
        let pad = DVec3::splat(PAD);
        let mut entries: Vec<Entry> = boxes
            .iter()
            .enumerate()
            .map(|(i, b)| {
                let bounds = Aabb { lo: b.lo - pad, hi: b.hi + pad };
                Entry { item: i as u32, bounds, centre: bounds.centre() }
            })
            .collect();
        let mut nodes = Vec::with_capacity(2 * entries.len() / MAX_LEAF + 1);
        if !entries.is_empty() {
            build(&mut entries, 0, 0, &mut nodes);
        }
        Self { nodes, items: entries.iter().map(|e| e.item).collect() }
    }

    /// The nearest hit with `t ∈ (t_min, t_max)`: `hit(item, limit)` intersects one item,
    /// returning its hit `(t, payload)` with `t < limit`, if any. Ties (equal `t`) go to the
    /// lowest item index, so the answer does not depend on the tree's order: an item of lower
    /// index than the best so far is asked with `limit` one step above the best `t`.
    pub fn nearest<P: Copy>(
        &self,
        ray: &Ray,
        t_min: f64,
        t_max: f64,
        mut hit: impl FnMut(u32, f64) -> Option<(f64, P)>,
    ) -> Option<(u32, f64, P)> {
        let root = self.nodes.first()?;
        let t_root = root.bounds.entry(ray, t_min, t_max)?;
        let mut best: Option<(u32, f64, P)> = None;
        let mut t_best = t_max;
        let mut stack = [(0u32, 0.0f64); MAX_DEPTH + 2];
        stack[0] = (0, t_root);
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let (at, t_enter) = stack[top];
            // A tie at t_best may still win for a lower index, so only boxes entered beyond it go.
            if t_enter > t_best {
                continue;
            }
            let node = &self.nodes[at as usize];
            if node.count > 0 {
                for &item in &self.items[node.index as usize..(node.index + node.count) as usize] {
                    let limit = match best {
                        Some((b, t, _)) if item < b => t.next_up(),
                        _ => t_best,
                    };
                    if let Some((t, p)) = hit(item, limit) {
                        t_best = t;
                        best = Some((item, t, p));
                    }
                }
                continue;
            }
            let child = |i: u32| self.nodes[i as usize].bounds.entry(ray, t_min, t_best).map(|t| (i, t));
            match (child(at + 1), child(node.index)) {
                (Some(a), Some(b)) => {
                    let (near, far) = if a.1 <= b.1 { (a, b) } else { (b, a) };
                    stack[top] = far;
                    stack[top + 1] = near;
                    top += 2;
                }
                (Some(only), None) | (None, Some(only)) => {
                    stack[top] = only;
                    top += 1;
                }
                (None, None) => {}
            }
        }
        best
    }

    /// An item whose box the ray meets within `[t_min, t_max]` and for which `test(item)`
    /// holds, if any (a shadow ray's query: it stops at the first found). Items are asked
    /// nearest box first, so occluders near the ray's origin are found early.
    pub fn find(&self, ray: &Ray, t_min: f64, t_max: f64, mut test: impl FnMut(u32) -> bool) -> Option<u32> {
        let root = self.nodes.first()?;
        root.bounds.entry(ray, t_min, t_max)?;
        let mut stack = [0u32; MAX_DEPTH + 2];
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let at = stack[top];
            let node = &self.nodes[at as usize];
            if node.count > 0 {
                let items = &self.items[node.index as usize..(node.index + node.count) as usize];
                if let Some(&item) = items.iter().find(|&&i| test(i)) {
                    return Some(item);
                }
                continue;
            }
            let child = |i: u32| self.nodes[i as usize].bounds.entry(ray, t_min, t_max).map(|t| (i, t));
            match (child(at + 1), child(node.index)) {
                (Some(a), Some(b)) => {
                    let (near, far) = if a.1 <= b.1 { (a.0, b.0) } else { (b.0, a.0) };
                    stack[top] = far;
                    stack[top + 1] = near;
                    top += 2;
                }
                (Some((only, _)), None) | (None, Some((only, _))) => {
                    stack[top] = only;
                    top += 1;
                }
                (None, None) => {}
            }
        }
        None
    }

    /// Calls `visit(item)` for every item whose box meets the ball of `radius` about `centre`
    /// (the squared distance from the centre to the box, `Σ max(lo − c, 0, c − hi)²`, at most
    /// `radius²`), in no particular order.
    pub fn within(&self, centre: DVec3, radius: f64, mut visit: impl FnMut(u32)) {
        if self.nodes.is_empty() {
            return;
        }
        let meets = |b: &Aabb| {
            let d = (b.lo - centre).max(centre - b.hi).max(DVec3::ZERO);
            d.length_squared() <= radius * radius
        };
        let mut stack = [0u32; MAX_DEPTH + 2];
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let at = stack[top];
            let node = &self.nodes[at as usize];
            if !meets(&node.bounds) {
                continue;
            }
            if node.count > 0 {
                self.items[node.index as usize..(node.index + node.count) as usize].iter().for_each(|&i| visit(i));
            } else {
                stack[top] = node.index;
                stack[top + 1] = at + 1;
                top += 2;
            }
        }
    }
}

/// Builds the subtree over `entries` (reordered into leaf order; `offset` is the position of
/// `entries[0]` in the whole list) at `depth`; returns its node.
fn build(entries: &mut [Entry], offset: usize, depth: usize, nodes: &mut Vec<Node>) -> u32 {
    let bounds = entries.iter().fold(Aabb::EMPTY, |b, e| b.union(e.bounds));
    let me = nodes.len() as u32;
    let n = entries.len();
    nodes.push(Node { bounds, index: offset as u32, count: n as u32 });
    if n <= 1 || depth >= MAX_DEPTH {
        return me;
    }
    let Some(mid) = split(entries, &bounds) else { return me };
    let (left, right) = entries.split_at_mut(mid);
    build(left, offset, depth + 1, nodes);
    let r = build(right, offset + mid, depth + 1, nodes);
    nodes[me as usize] = Node { bounds, index: r, count: 0 };
    me
}

/// The SAH split of `entries` (box `bounds`): reorders them so that `entries[..k]` is the left
/// child and returns `k`, or `None` when a leaf is cheaper (only for at most [`MAX_LEAF`]).
/// Centroids that all coincide are split in half by index.
fn split(entries: &mut [Entry], bounds: &Aabb) -> Option<usize> {
    let n = entries.len();
    let (clo, chi) =
        entries.iter().fold((DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)), |(lo, hi), e| {
            (lo.min(e.centre), hi.max(e.centre))
        });
    let ext = chi - clo;
    let area = bounds.area().max(f64::MIN_POSITIVE);
    // Best (cost, axis, bins on the left).
    let mut best: Option<(f64, usize, usize)> = None;
    for axis in 0..3 {
        if ext[axis] <= 0.0 {
            continue;
        }
        let mut boxes = [Aabb::EMPTY; BINS];
        let mut counts = [0usize; BINS];
        for e in entries.iter() {
            let b = bin(e, axis, clo, ext);
            boxes[b] = boxes[b].union(e.bounds);
            counts[b] += 1;
        }
        // Sweep from the right: areas and counts of bins k.. for every k.
        let mut right_area = [0.0; BINS];
        let mut right_count = [0usize; BINS];
        let (mut acc, mut cnt) = (Aabb::EMPTY, 0);
        for k in (1..BINS).rev() {
            acc = acc.union(boxes[k]);
            cnt += counts[k];
            right_area[k] = acc.area();
            right_count[k] = cnt;
        }
        let (mut acc, mut cnt) = (Aabb::EMPTY, 0);
        for k in 1..BINS {
            acc = acc.union(boxes[k - 1]);
            cnt += counts[k - 1];
            if cnt == 0 || right_count[k] == 0 {
                continue;
            }
            let cost = TRAVERSAL_COST + (acc.area() * cnt as f64 + right_area[k] * right_count[k] as f64) / area;
            if best.is_none_or(|(c, _, _)| cost < c) {
                best = Some((cost, axis, k));
            }
        }
    }
    match best {
        Some((cost, _, _)) if n <= MAX_LEAF && cost >= n as f64 => None,
        Some((_, axis, k)) => Some(partition(entries, |e| bin(e, axis, clo, ext) < k)),
        None if n <= MAX_LEAF => None,
        None => Some(n / 2),
    }
}

/// The bin of `e`'s centroid along `axis` over the centroid bounds from `clo`, extent `ext`.
fn bin(e: &Entry, axis: usize, clo: DVec3, ext: DVec3) -> usize {
    (((e.centre[axis] - clo[axis]) / ext[axis] * BINS as f64) as usize).min(BINS - 1)
}

/// Stable partition: entries satisfying `left` first, each side in its former order; returns
/// how many satisfy it.
fn partition(entries: &mut [Entry], left: impl Fn(&Entry) -> bool) -> usize {
    let (l, r): (Vec<Entry>, Vec<Entry>) = entries.iter().partition(|e| left(e));
    let k = l.len();
    for (slot, e) in entries.iter_mut().zip(l.into_iter().chain(r)) {
        *slot = e;
    }
    k
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    /// Ray against an axis-aligned box, nearest entry beyond `t_min` (exactly the box a test
    /// primitive is).
    fn hit_box(b: &Aabb, ray: &Ray, t_min: f64, limit: f64) -> Option<(f64, ())> {
        let a = (b.lo - ray.origin) * ray.inv_dir;
        let c = (b.hi - ray.origin) * ray.inv_dir;
        let (t0, t1) = (a.min(c).max_element(), a.max(c).min_element());
        (t0 <= t1 && t0 > t_min && t0 < limit).then_some((t0, ()))
    }

    #[test]
    fn nearest_and_any_match_brute_force_with_ties_to_the_lowest_index() {
        let mut rng = Rng::new(9);
        let mut boxes = Vec::new();
        for _ in 0..600 {
            let c = DVec3::new(rng.range(-20.0, 20.0), rng.range(-5.0, 0.0), rng.range(-20.0, 20.0));
            let h = DVec3::new(rng.range(0.05, 3.0), rng.range(0.05, 1.0), rng.range(0.05, 0.5));
            boxes.push(Aabb { lo: c - h, hi: c + h });
        }
        // Exact duplicates (later indices) tie with their originals.
        for i in 0..40 {
            boxes.push(boxes[i * 7]);
        }
        let bvh = Bvh::new(&boxes);
        let (mut hits, mut ties) = (0, 0);
        for k in 0..3000 {
            let o = DVec3::new(rng.range(-25.0, 25.0), rng.range(-6.0, 1.0), rng.range(-25.0, 25.0));
            let d = DVec3::new(rng.range(-1.0, 1.0), rng.range(-0.3, 0.3), rng.range(-1.0, 1.0));
            let ray = Ray::new(o, d);
            let t_max = if k % 3 == 0 { rng.range(0.5, 10.0) } else { f64::INFINITY };
            let fast = bvh.nearest(&ray, 0.0, t_max, |i, limit| hit_box(&boxes[i as usize], &ray, 0.0, limit));
            let mut slow: Option<(u32, f64, ())> = None;
            for (i, b) in boxes.iter().enumerate() {
                if let Some((t, ())) = hit_box(b, &ray, 0.0, slow.map_or(t_max, |s| s.1)) {
                    slow = Some((i as u32, t, ()));
                }
            }
            assert_eq!(fast, slow, "ray {k}");
            if let Some((i, t, ())) = slow {
                hits += 1;
                ties += usize::from(
                    boxes
                        .iter()
                        .enumerate()
                        .any(|(j, b)| j != i as usize && hit_box(b, &ray, 0.0, t.next_up()).is_some_and(|h| h.0 == t)),
                );
            }
            let found = bvh.find(&ray, 0.0, t_max, |i| hit_box(&boxes[i as usize], &ray, 0.0, t_max).is_some());
            assert_eq!(found.is_some(), slow.is_some(), "ray {k}");
            assert!(found.is_none_or(|i| hit_box(&boxes[i as usize], &ray, 0.0, t_max).is_some()), "ray {k}");
            // The ball query lists exactly the boxes within the radius.
            let r = rng.range(0.0, 3.0);
            let mut near = Vec::new();
            bvh.within(o, r, |i| near.push(i));
            near.sort_unstable();
            let expect: Vec<u32> = (0..boxes.len() as u32)
                .filter(|&i| {
                    let b = &boxes[i as usize];
                    let d = (b.lo - PAD - o).max(o - b.hi - PAD).max(DVec3::ZERO);
                    d.length_squared() <= r * r
                })
                .collect();
            assert_eq!(near, expect, "ray {k}");
        }
        // The rays must exercise both hits and ties for the test to mean anything.
        assert!(hits > 1000 && ties > 10, "{hits} hits, {ties} ties");
    }

    #[test]
    fn empty_and_single_hierarchies() {
        let ray = Ray::new(DVec3::ZERO, DVec3::Z);
        let empty = Bvh::new(&[]);
        assert_eq!(empty.nearest(&ray, 0.0, f64::INFINITY, |_, _| Some((1.0, ()))), None);
        assert_eq!(empty.find(&ray, 0.0, f64::INFINITY, |_| true), None);
        empty.within(DVec3::ZERO, 9.0, |_| panic!("empty"));
        let one = Bvh::new(&[Aabb { lo: DVec3::new(-1.0, -1.0, 4.0), hi: DVec3::new(1.0, 1.0, 5.0) }]);
        assert_eq!(one.nearest(&ray, 0.0, f64::INFINITY, |i, _| Some((4.0, i))), Some((0, 4.0, 0)));
        // Boxes the ray passes beyond its range are not asked.
        assert_eq!(one.nearest(&ray, 0.0, 3.0, |_, _| panic!("asked")), None::<(u32, f64, ())>);
        assert_eq!(one.find(&ray, 0.0, 3.0, |_| panic!("asked")), None);
        assert_eq!(one.find(&ray, 0.0, 9.0, |_| true), Some(0));
    }

    #[test]
    fn surface_area_splits_separate_clusters() {
        // Two far clusters of 8 boxes: the root splits them, so a ray through one cluster
        // never asks the other's boxes.
        let cluster = |x: f64| {
            (0..8).map(move |k| {
                let c = DVec3::new(x + 0.3 * f64::from(k), 0.0, 0.0);
                Aabb { lo: c - 0.1, hi: c + 0.1 }
            })
        };
        let boxes: Vec<Aabb> = cluster(0.0).chain(cluster(100.0)).collect();
        let bvh = Bvh::new(&boxes);
        let ray = Ray::new(DVec3::new(0.0, 0.0, -5.0), DVec3::Z);
        let mut asked = Vec::new();
        bvh.nearest(&ray, 0.0, f64::INFINITY, |i, _| {
            asked.push(i);
            None::<(f64, ())>
        });
        assert!(!asked.is_empty() && asked.iter().all(|&i| i < 8), "{asked:?}");
    }
}
