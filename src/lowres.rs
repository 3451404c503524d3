//! The low-resolution remesher of ReMatching (Maggioli, Baieri, Rodolà, Melzi, ECCV 2024),
//! reimplemented from the upstream `filthynobleman/rematching` (MIT, © 2024 F. Maggioli;
//! `docs/matching.md`), and its weight map.
//!
//! 1. Voronoi farthest-point sampling with graph geodesics (Dijkstra on the edge graph,
//!    Euclidean edge lengths): the first sample is the upstream's (`std::mt19937(0)` drawn
//!    through libstdc++'s `uniform_int_distribution(0, n − 1)`), each next one the vertex
//!    farthest from the samples (ties broken by the upstream's heap, replayed), the cells
//!    (Voronoi partition) and distances updated by a Dijkstra from each new sample.
//! 2. Closed-ball repair (manifold inputs only): every cell, every union of two cells that
//!    share a triangle and every union of three cells meeting at a triangle must have
//!    Euler characteristic 1, accumulated over the input's elements as the upstream does
//!    (interior vertices in the region's cells +1, interior edges touching it −1, triangles
//!    touching it +1). A failing cell gains its vertex farthest from the samples; a failing
//!    pair, the farther endpoint of the edges joining the two cells (the farthest such);
//!    a failing triple, per triangle meeting the three cells its vertex farthest from the
//!    samples that is not a sample. Repeated until nothing fails.
//! 3. Dual mesh: one vertex per sample at its original position, one triangle per input
//!    triangle whose vertices lie in three different cells (cells in the input triangle's
//!    order, so orientation is inherited), duplicates dropped, in input order.
//! 4. Clean-up (the upstream `CleanUp`): unreferenced vertices dropped, vertices merged
//!    when their coordinates round to the same point of a 1e-4 grid (input units), triangles
//!    that repeat a vertex dropped; non-manifold edges keep their two largest triangles,
//!    non-manifold vertices are split per fan; components with at most 1 % of the area or
//!    at most 3 triangles are removed.
//! 5. Weight map U (n_input × n_low): each input vertex projected on the low-resolution
//!    mesh (CGAL's AABB tree), its barycentric coordinates in the closest triangle.
//!
//! Deviations from the upstream, none of which changes the sample set: vertex and triangle
//! order are first-appearance order (the upstream's follow hash tables); the first sample
//! ignores the rejection step of the distribution (taken with probability n / 2³²).

use std::collections::{BTreeSet, HashMap, HashSet};

use anyhow::{bail, Context, Result};
use serde::Serialize;

use crate::distance::TriangleTree;
use crate::geodesics::EdgeGraph;
use crate::mesh::{cross, dot, norm, sub, Mesh};

/// The first output of `std::mt19937(0)`.
const MT19937_SEED0_FIRST: u64 = 2_357_136_044;

/// Vertices whose coordinates round to one point of this grid are merged (input units).
const MERGE_GRID: f64 = 1e-4;

/// Components with at most this fraction of the area are removed.
const SMALL_COMPONENT_AREA: f64 = 0.01;

/// What the remesher did.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct LowResStats {
    /// Samples asked for.
    pub requested: usize,
    /// Samples after the closed-ball repair.
    pub samples: usize,
    /// Rounds of the repair that added samples.
    pub repair_rounds: usize,
    /// Whether the repair ran (the input is edge- and vertex-manifold).
    pub repaired: bool,
    /// Vertices and triangles the clean-up removed.
    pub removed_vertices: usize,
    pub removed_triangles: usize,
}

/// A low-resolution remesh and how it relates to its input.
pub struct LowRes {
    /// Its vertices sit on input vertices; triangles oriented as the input's.
    pub mesh: Mesh,
    /// Per low-resolution vertex, the 0-based input vertex it sits on.
    pub origin: Vec<u32>,
    pub weights: WeightMap,
    pub stats: LowResStats,
}

/// A barycentric weight map U: per input vertex (row), three (low-resolution vertex,
/// weight) entries whose weights sum to 1; U f interpolates a function f on the
/// low-resolution vertices to the input's.
#[derive(Clone, Debug, PartialEq)]
pub struct WeightMap {
    pub cols: usize,
    pub rows: Vec<[(u32, f64); 3]>,
}

impl WeightMap {
    /// U f for a function f with one value per low-resolution vertex.
    pub fn apply(&self, f: &[f64]) -> Vec<f64> {
        self.rows
            .iter()
            .map(|r| r.iter().map(|&(j, w)| w * f[j as usize]).sum())
            .collect()
    }

    /// Matrix Market coordinate format (1-based, rows × cols, 3 entries per row; the
    /// upstream's export), shortest round-trip numbers.
    pub fn to_matrix_market(&self) -> String {
        use std::fmt::Write as _;
        let mut s = format!(
            "%%MatrixMarket matrix coordinate real general\n% taco lowres: barycentric weights, rows = input vertices, columns = low-resolution vertices\n{} {} {}\n",
            self.rows.len(),
            self.cols,
            3 * self.rows.len()
        );
        for (i, r) in self.rows.iter().enumerate() {
            for &(j, w) in r {
                writeln!(s, "{} {} {w:?}", i + 1, j + 1).expect("string write");
            }
        }
        s
    }
}

/// Remeshes `mesh` to about `n` vertices (more after the repair), see the module
/// documentation. `manifold`: whether the input is edge- and vertex-manifold (the repair
/// runs only then, as upstream).
pub fn lowres(mesh: &Mesh, n: usize, manifold: bool) -> Result<LowRes> {
    let nv = mesh.n_vertices();
    if n < 4 {
        bail!("a low-resolution mesh needs at least 4 samples, not {n}");
    }
    if nv == 0 || mesh.triangles.is_empty() {
        bail!("the mesh has no triangles");
    }
    let graph = EdgeGraph::new(mesh);
    let first = ((MT19937_SEED0_FIRST * nv as u64) >> 32) as u32;
    let mut cells = Voronoi::new(&graph, nv, first);
    while cells.samples.len() < n.min(nv) {
        let v = cells.farthest.top();
        if cells.dist[v as usize] == 0.0 {
            break; // every vertex is a sample
        }
        cells.add(&graph, v);
    }
    let mut stats = LowResStats {
        requested: n,
        repaired: manifold,
        ..Default::default()
    };
    if manifold {
        let boundary = Boundary::of(mesh);
        loop {
            let added = repair_round(mesh, &boundary, &cells);
            if added.is_empty() {
                break;
            }
            stats.repair_rounds += 1;
            for v in added {
                cells.add(&graph, v);
            }
        }
    }
    stats.samples = cells.samples.len();
    let (low, origin) = dual_mesh(mesh, &cells);
    let dual_faces = low.n_faces();
    let (low, origin) = clean_up(low, origin);
    stats.removed_vertices = stats.samples.saturating_sub(low.n_vertices());
    stats.removed_triangles = dual_faces.saturating_sub(low.n_faces());
    if low.triangles.is_empty() {
        bail!("the low-resolution mesh has no triangles left (too few samples for this shape?)");
    }
    let weights = weight_map(mesh, &low)?;
    Ok(LowRes {
        mesh: low,
        origin,
        weights,
        stats,
    })
}

/// A Voronoi partition by graph geodesics, grown one sample at a time.
struct Voronoi {
    samples: Vec<u32>,
    /// Per vertex, the index of its cell's sample in `samples`.
    cell: Vec<u32>,
    /// Per vertex, its distance to the nearest sample.
    dist: Vec<f64>,
    is_sample: Vec<bool>,
    /// The distances in the upstream's heap, whose top is the next sample.
    farthest: FarthestHeap,
}

impl Voronoi {
    /// The partition of one sample, `first`.
    fn new(graph: &EdgeGraph, n: usize, first: u32) -> Voronoi {
        let mut dist = vec![f64::INFINITY; n];
        graph.add_source(first, &mut dist, |_| {});
        Voronoi {
            samples: vec![first],
            cell: vec![0; n],
            farthest: FarthestHeap::new(&dist),
            dist,
            is_sample: (0..n).map(|v| v == first as usize).collect(),
        }
    }

    fn add(&mut self, graph: &EdgeGraph, v: u32) {
        if self.is_sample[v as usize] {
            return;
        }
        let index = self.samples.len() as u32;
        let (cell, heap) = (&mut self.cell, &mut self.farthest);
        let dist = &mut self.dist;
        let mut settled = Vec::new();
        graph.add_source(v, dist, |w| settled.push(w));
        for w in settled {
            cell[w as usize] = index;
            heap.lower(w, dist[w as usize]);
        }
        self.samples.push(v);
        self.is_sample[v as usize] = true;
    }
}

/// The upstream's indexed binary max-heap of distances (CUT's `MinHeap` with negated keys),
/// kept operation for operation so that ties between equally far vertices go the
/// upstream's way: built by inserting vertices 0, 1, …; a vertex's key lowered when
/// Dijkstra settles it, in settling order.
struct FarthestHeap {
    /// (−distance, vertex), a binary min-heap.
    nodes: Vec<(f64, u32)>,
    /// Per vertex, its node.
    position: Vec<usize>,
}

impl FarthestHeap {
    fn new(dist: &[f64]) -> FarthestHeap {
        let mut h = FarthestHeap {
            nodes: Vec::with_capacity(dist.len()),
            position: Vec::with_capacity(dist.len()),
        };
        for (v, &d) in dist.iter().enumerate() {
            h.position.push(v);
            h.nodes.push((-d, v as u32));
            h.move_up(v);
        }
        h
    }

    /// The farthest vertex.
    fn top(&self) -> u32 {
        self.nodes[0].1
    }

    fn swap(&mut self, a: usize, b: usize) {
        self.nodes.swap(a, b);
        self.position[self.nodes[a].1 as usize] = a;
        self.position[self.nodes[b].1 as usize] = b;
    }

    fn move_up(&mut self, mut node: usize) {
        while node != 0 {
            let parent = (node - 1) / 2;
            if self.nodes[parent].0 < self.nodes[node].0 {
                break;
            }
            self.swap(parent, node);
            node = parent;
        }
    }

    fn move_down(&mut self, mut node: usize) {
        let n = self.nodes.len();
        loop {
            let mut child = 2 * node + 1;
            if child >= n {
                break;
            }
            if child + 1 < n && self.nodes[child].0 > self.nodes[child + 1].0 {
                child += 1;
            }
            if self.nodes[child].0 > self.nodes[node].0 {
                break;
            }
            self.swap(node, child);
            node = child;
        }
    }

    /// Lowers the distance of `v` to `d` (no change when not lower).
    fn lower(&mut self, v: u32, d: f64) {
        let node = self.position[v as usize];
        if -d > self.nodes[node].0 {
            self.nodes[node].0 = -d;
            self.move_down(node);
        }
    }
}

/// The input's boundary: edges of one triangle and their vertices.
struct Boundary {
    edges: Vec<(u32, u32, bool)>,
    vertex: Vec<bool>,
}

impl Boundary {
    fn of(mesh: &Mesh) -> Boundary {
        let mut count: HashMap<(u32, u32), u32> = HashMap::new();
        for t in &mesh.triangles {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                *count.entry((a.min(b), a.max(b))).or_default() += 1;
            }
        }
        let mut vertex = vec![false; mesh.n_vertices()];
        let mut edges: Vec<(u32, u32, bool)> = count
            .into_iter()
            .map(|((a, b), c)| (a, b, c == 1))
            .collect();
        edges.sort_unstable();
        for &(a, b, on) in &edges {
            if on {
                vertex[a as usize] = true;
                vertex[b as usize] = true;
            }
        }
        Boundary { edges, vertex }
    }
}

/// A region of the repair: 1, 2 or 3 cells, sorted.
type Region = Vec<u32>;

/// One round of the closed-ball check: the vertices to add as samples (none: done).
fn repair_round(mesh: &Mesh, boundary: &Boundary, cells: &Voronoi) -> BTreeSet<u32> {
    let (p, d) = (&cells.cell, &cells.dist);
    let ns = cells.samples.len();
    let mut regions: Vec<Region> = (0..ns as u32).map(|c| vec![c]).collect();
    let mut index: HashMap<Region, usize> = HashMap::new();
    // Per cell, the regions that contain it.
    let mut of_cell: Vec<Vec<usize>> = (0..ns).map(|c| vec![c]).collect();
    let mut add_region = |r: Region, regions: &mut Vec<Region>, of_cell: &mut Vec<Vec<usize>>| {
        if !index.contains_key(&r) {
            let i = regions.len();
            for &c in &r {
                of_cell[c as usize].push(i);
            }
            index.insert(r.clone(), i);
            regions.push(r);
        }
    };
    // Per cell its vertex farthest from the samples; per adjacent pair the farther end of
    // the edges joining them (the farthest); per triple the candidates of its triangles.
    let mut farthest: Vec<(u32, f64)> = cells.samples.iter().map(|&s| (s, 0.0)).collect();
    let mut bound_break: HashMap<(u32, u32), (u32, f64)> = HashMap::new();
    let mut midpoints: HashMap<Region, Vec<u32>> = HashMap::new();
    for t in &mesh.triangles {
        for &v in t {
            let c = p[v as usize] as usize;
            if d[v as usize] > farthest[c].1 {
                farthest[c] = (v, d[v as usize]);
            }
        }
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            let (ca, cb) = (p[a as usize], p[b as usize]);
            if ca == cb {
                continue;
            }
            let key = (ca.min(cb), ca.max(cb));
            let far = if d[b as usize] > d[a as usize] {
                (b, d[b as usize])
            } else {
                (a, d[a as usize])
            };
            match bound_break.get_mut(&key) {
                None => {
                    add_region(vec![key.0, key.1], &mut regions, &mut of_cell);
                    bound_break.insert(key, far);
                }
                Some(best) if far.1 > best.1 => *best = far,
                Some(_) => {}
            }
        }
        let c = t.map(|v| p[v as usize]);
        if c[0] == c[1] || c[1] == c[2] || c[2] == c[0] {
            continue;
        }
        let mut r = c.to_vec();
        r.sort_unstable();
        // The triangle's vertices by decreasing distance (stable: input order among ties).
        let mut by_distance = *t;
        by_distance.sort_by(|&x, &y| d[y as usize].total_cmp(&d[x as usize]));
        let list = midpoints.entry(r.clone()).or_default();
        if let Some(&v) = by_distance.iter().find(|&&v| !cells.is_sample[v as usize]) {
            list.push(v);
        }
        add_region(r, &mut regions, &mut of_cell);
    }
    // Euler characteristics, accumulated as the upstream's region dictionary does.
    let mut chi = vec![0i64; regions.len()];
    let mut touching = |cs: &[u32], delta: i64, scratch: &mut Vec<usize>| {
        scratch.clear();
        for &c in cs {
            scratch.extend_from_slice(&of_cell[c as usize]);
        }
        scratch.sort_unstable();
        scratch.dedup();
        for &r in scratch.iter() {
            chi[r] += delta;
        }
    };
    let mut scratch = Vec::new();
    for (&c, &on_boundary) in p.iter().zip(&boundary.vertex) {
        if !on_boundary {
            touching(&[c], 1, &mut scratch);
        }
    }
    for &(a, b, on_boundary) in &boundary.edges {
        if !on_boundary {
            touching(&[p[a as usize], p[b as usize]], -1, &mut scratch);
        }
    }
    for t in &mesh.triangles {
        touching(&t.map(|v| p[v as usize]), 1, &mut scratch);
    }
    let mut added = BTreeSet::new();
    for (r, cs) in regions.iter().enumerate() {
        if chi[r] == 1 {
            continue;
        }
        match cs.len() {
            1 => {
                added.insert(farthest[cs[0] as usize].0);
            }
            2 => {
                let v = bound_break[&(cs[0], cs[1])].0;
                if !cells.is_sample[v as usize] {
                    added.insert(v);
                }
            }
            _ => added.extend(midpoints[cs].iter().copied()),
        }
    }
    added.retain(|&v| !cells.is_sample[v as usize]);
    added
}

/// The triangles of the dual mesh (cells of input triangles meeting three cells, rotated
/// to start at the smallest, first appearances in input order).
fn dual_triangles(mesh: &Mesh, cells: &Voronoi) -> Vec<[u32; 3]> {
    let mut seen = HashSet::new();
    let mut out = Vec::new();
    for t in &mesh.triangles {
        let c = t.map(|v| cells.cell[v as usize]);
        if c[0] == c[1] || c[1] == c[2] || c[2] == c[0] {
            continue;
        }
        let k = (0..3).min_by_key(|&k| c[k]).expect("three cells");
        let r = [c[k], c[(k + 1) % 3], c[(k + 2) % 3]];
        if seen.insert(r) {
            out.push(r);
        }
    }
    out
}

/// The dual mesh and, per vertex, its input vertex.
fn dual_mesh(mesh: &Mesh, cells: &Voronoi) -> (Mesh, Vec<u32>) {
    let positions = cells
        .samples
        .iter()
        .map(|&s| mesh.positions[s as usize])
        .collect();
    (
        Mesh::new(positions, dual_triangles(mesh, cells)),
        cells.samples.clone(),
    )
}

/// Keeps the vertices `keep` says (in order) and the triangles all of whose vertices are
/// kept, renumbered.
fn keep_vertices(mesh: Mesh, origin: Vec<u32>, keep: &[bool]) -> (Mesh, Vec<u32>) {
    let mut new_index = vec![u32::MAX; keep.len()];
    let mut positions = Vec::new();
    let mut new_origin = Vec::new();
    for (v, &k) in keep.iter().enumerate() {
        if k {
            new_index[v] = positions.len() as u32;
            positions.push(mesh.positions[v]);
            new_origin.push(origin[v]);
        }
    }
    let triangles = mesh
        .triangles
        .iter()
        .filter(|t| t.iter().all(|&v| keep[v as usize]))
        .map(|t| t.map(|v| new_index[v as usize]))
        .collect();
    (Mesh::new(positions, triangles), new_origin)
}

fn drop_unreferenced(mesh: Mesh, origin: Vec<u32>) -> (Mesh, Vec<u32>) {
    let mut used = vec![false; mesh.n_vertices()];
    for t in &mesh.triangles {
        for &v in t {
            used[v as usize] = true;
        }
    }
    keep_vertices(mesh, origin, &used)
}

/// The upstream's `CleanUp` (see the module documentation).
fn clean_up(mesh: Mesh, origin: Vec<u32>) -> (Mesh, Vec<u32>) {
    let (mut mesh, origin) = drop_unreferenced(mesh, origin);
    // Merge vertices on one grid point into the first of them.
    let mut first: HashMap<[i64; 3], u32> = HashMap::new();
    let mut to = vec![0u32; mesh.n_vertices()];
    for (v, p) in mesh.positions.iter().enumerate() {
        let key = p.map(|x| (x / MERGE_GRID).round() as i64);
        to[v] = *first.entry(key).or_insert(v as u32);
    }
    for t in &mut mesh.triangles {
        *t = t.map(|v| to[v as usize]);
    }
    mesh.triangles
        .retain(|t| t[0] != t[1] && t[1] != t[2] && t[2] != t[0]);
    let (mesh, origin) = drop_unreferenced(mesh, origin);
    let mesh = keep_two_largest_per_edge(mesh);
    let (mesh, origin) = split_fans(mesh, origin);
    remove_small_components(mesh, origin)
}

fn edge_key(a: u32, b: u32) -> (u32, u32) {
    (a.min(b), a.max(b))
}

/// Per undirected edge, the triangles that use it.
fn triangles_by_edge(mesh: &Mesh) -> HashMap<(u32, u32), Vec<usize>> {
    let mut by_edge: HashMap<(u32, u32), Vec<usize>> = HashMap::new();
    for (i, t) in mesh.triangles.iter().enumerate() {
        for k in 0..3 {
            by_edge
                .entry(edge_key(t[k], t[(k + 1) % 3]))
                .or_default()
                .push(i);
        }
    }
    by_edge
}

/// Edges with more than two triangles keep their two largest (ties: lower index).
fn keep_two_largest_per_edge(mut mesh: Mesh) -> Mesh {
    let by_edge = triangles_by_edge(&mesh);
    let mut drop = vec![false; mesh.n_faces()];
    for tris in by_edge.values().filter(|t| t.len() > 2) {
        let mut sorted = tris.clone();
        sorted.sort_by(|&x, &y| {
            let (ax, ay) = (
                mesh.triangle_area(&mesh.triangles[x]),
                mesh.triangle_area(&mesh.triangles[y]),
            );
            ay.total_cmp(&ax).then(x.cmp(&y))
        });
        for &t in &sorted[2..] {
            drop[t] = true;
        }
    }
    let mut i = 0;
    mesh.triangles.retain(|_| {
        i += 1;
        !drop[i - 1]
    });
    mesh
}

/// Vertices whose triangles form several edge-connected fans get one copy per extra fan.
fn split_fans(mut mesh: Mesh, mut origin: Vec<u32>) -> (Mesh, Vec<u32>) {
    let n = mesh.n_vertices();
    let mut around: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (i, t) in mesh.triangles.iter().enumerate() {
        for &v in t {
            around[v as usize].push(i);
        }
    }
    for (v, tris) in around.iter().enumerate() {
        if tris.len() < 2 {
            continue;
        }
        // Fans: union-find over the triangles around v sharing an edge through v.
        let mut parent: Vec<usize> = (0..tris.len()).collect();
        fn find(parent: &mut [usize], x: usize) -> usize {
            let mut r = x;
            while parent[r] != r {
                r = parent[r];
            }
            parent[x] = r;
            r
        }
        let mut by_other: HashMap<u32, usize> = HashMap::new();
        for (k, &t) in tris.iter().enumerate() {
            for &w in &mesh.triangles[t] {
                if w as usize == v {
                    continue;
                }
                match by_other.get(&w) {
                    Some(&j) => {
                        let (a, b) = (find(&mut parent, j), find(&mut parent, k));
                        parent[a.max(b)] = a.min(b);
                    }
                    None => {
                        by_other.insert(w, k);
                    }
                }
            }
        }
        let mut copy_of_root: HashMap<usize, u32> = HashMap::new();
        let root0 = find(&mut parent, 0);
        for (k, &t) in tris.iter().enumerate() {
            let root = find(&mut parent, k);
            if root == root0 {
                continue;
            }
            let copy = *copy_of_root.entry(root).or_insert_with(|| {
                mesh.positions.push(mesh.positions[v]);
                origin.push(origin[v]);
                (mesh.positions.len() - 1) as u32
            });
            for w in &mut mesh.triangles[t] {
                if *w as usize == v {
                    *w = copy;
                }
            }
        }
    }
    (mesh, origin)
}

/// Removes edge-connected components with at most 1 % of the area or at most 3 triangles.
fn remove_small_components(mut mesh: Mesh, origin: Vec<u32>) -> (Mesh, Vec<u32>) {
    let nf = mesh.n_faces();
    let by_edge = triangles_by_edge(&mesh);
    let mut component = vec![usize::MAX; nf];
    let mut sizes: Vec<(usize, f64)> = Vec::new();
    for start in 0..nf {
        if component[start] != usize::MAX {
            continue;
        }
        let c = sizes.len();
        sizes.push((0, 0.0));
        let mut stack = vec![start];
        component[start] = c;
        while let Some(f) = stack.pop() {
            let t = mesh.triangles[f];
            sizes[c].0 += 1;
            sizes[c].1 += mesh.triangle_area(&t);
            for k in 0..3 {
                for &g in &by_edge[&edge_key(t[k], t[(k + 1) % 3])] {
                    if component[g] == usize::MAX {
                        component[g] = c;
                        stack.push(g);
                    }
                }
            }
        }
    }
    let total: f64 = sizes.iter().map(|s| s.1).sum();
    let small: Vec<bool> = sizes
        .iter()
        .map(|&(count, area)| count <= 3 || area <= SMALL_COMPONENT_AREA * total)
        .collect();
    let mut i = 0;
    mesh.triangles.retain(|_| {
        i += 1;
        !small[component[i - 1]]
    });
    drop_unreferenced(mesh, origin)
}

/// Barycentric coordinates of `q` (a point of the triangle's plane) in triangle `t`.
fn barycentric(q: [f64; 3], a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> [f64; 3] {
    let n = cross(sub(b, a), sub(c, a));
    let nn = norm(n).powi(2);
    if nn == 0.0 {
        return [1.0, 0.0, 0.0]; // degenerate triangle: its first vertex
    }
    // q − a = λ_b (b − a) + λ_c (c − a) in the plane; the weights sum to 1 by construction.
    let l1 = dot(cross(sub(q, a), sub(c, a)), n) / nn;
    let l2 = dot(cross(sub(b, a), sub(q, a)), n) / nn;
    [1.0 - l1 - l2, l1, l2].map(|x| if x == 0.0 { 0.0 } else { x })
}

/// U: each input vertex projected on `low` (closest point, CGAL's AABB tree).
pub fn weight_map(input: &Mesh, low: &Mesh) -> Result<WeightMap> {
    let tree = TriangleTree::new(low).context("AABB tree of the low-resolution mesh")?;
    let closest = tree.closest(&input.positions)?;
    let rows = closest
        .point
        .iter()
        .zip(&closest.triangle)
        .map(|(&q, &t)| {
            let tri = low.triangles[t as usize];
            let [a, b, c] = tri.map(|v| low.positions[v as usize]);
            let l = barycentric(q, a, b, c);
            [(tri[0], l[0]), (tri[1], l[1]), (tri[2], l[2])]
        })
        .collect();
    Ok(WeightMap {
        cols: low.n_vertices(),
        rows,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::surface::check;

    #[test]
    fn first_sample_is_libstdcxx_uniform_int_of_mt19937_seed_0() {
        // MT19937 (Matsumoto & Nishimura 1998) seeded with 0: initialisation, one twist of
        // the first word, tempering — its first output is the constant.
        let mut mt = [0u32; 624];
        for i in 1..624 {
            mt[i] = 1_812_433_253u32
                .wrapping_mul(mt[i - 1] ^ (mt[i - 1] >> 30))
                .wrapping_add(i as u32);
        }
        let y = (mt[0] & 0x8000_0000) | (mt[1] & 0x7fff_ffff);
        let mut x = mt[397] ^ (y >> 1) ^ if y & 1 == 1 { 0x9908_b0df } else { 0 };
        x ^= x >> 11;
        x ^= (x << 7) & 0x9d2c_5680;
        x ^= (x << 15) & 0xefc6_0000;
        x ^= x >> 18;
        assert_eq!(u64::from(x), MT19937_SEED0_FIRST);
        // Values printed by g++ 12 (Debian 12): std::uniform_int_distribution<int>(0, n-1)
        // on std::mt19937(0), which libstdc++ computes as (x · n) >> 32 for n < 2³².
        for (n, v) in [(4344u64, 2384u64), (27894, 15308), (52565, 28848), (7, 3)] {
            assert_eq!((MT19937_SEED0_FIRST * n) >> 32, v);
        }
    }

    #[test]
    fn sphere_and_torus_keep_their_topology() {
        for (mesh, n) in [
            (crate::synth::icosphere(4, 1.0), 200),
            (crate::synth::torus(60, 30, 3.0, 1.0), 300),
        ] {
            let before = check(&mesh).unwrap();
            let r = lowres(&mesh, n, true).unwrap();
            let after = check(&r.mesh).unwrap();
            assert!(after.manifold(), "{after:?}");
            assert_eq!(after.euler, before.euler);
            assert_eq!(after.boundary_cycles, before.boundary_cycles);
            assert_eq!(after.components, 1);
            assert!(r.mesh.n_vertices() >= n && r.stats.samples >= n);
            for (v, &o) in r.origin.iter().enumerate() {
                assert_eq!(r.mesh.positions[v], mesh.positions[o as usize]);
            }
            for (i, row) in r.weights.rows.iter().enumerate() {
                let sum: f64 = row.iter().map(|e| e.1).sum();
                assert!((sum - 1.0).abs() < 1e-12, "row {i} sums to {sum}");
            }
            // U reproduces the coordinates of the projections: close to the input's.
            let x: Vec<f64> = r.mesh.positions.iter().map(|p| p[0]).collect();
            let ux = r.weights.apply(&x);
            let err = ux
                .iter()
                .zip(&mesh.positions)
                .map(|(a, p)| (a - p[0]).abs())
                .fold(0.0, f64::max);
            assert!(err < 0.2, "{err}");
        }
    }

    #[test]
    fn matrix_market_lists_three_entries_per_row() {
        let w = WeightMap {
            cols: 3,
            rows: vec![[(0, 0.5), (1, 0.25), (2, 0.25)]],
        };
        let mm = w.to_matrix_market();
        let lines: Vec<&str> = mm.lines().collect();
        assert_eq!(lines[2], "1 3 3");
        assert_eq!(&lines[3..], ["1 1 0.5", "1 2 0.25", "1 3 0.25"]);
    }
}
