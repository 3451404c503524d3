//! FLANN bridge: kd-tree (`KDTreeSingleIndex`, squared L2) nearest neighbours in 3-D and
//! in any dimension, exact or with the authors' randomized trees.

#[cxx::bridge(namespace = "taco::ffi")]
mod bridge {
    /// Nearest data point per query: 0-based index and squared distance.
    struct NearestOut {
        index: Vec<u32>,
        sq_dist: Vec<f64>,
    }

    /// The two nearest data points per query (0-based, squared distances; `second` =
    /// `first` for an index of one point, and for the approximate search, which finds
    /// one) and the number of distances the search evaluated.
    struct NdNearestOut {
        first: Vec<u32>,
        first_sq_dist: Vec<f64>,
        second: Vec<u32>,
        second_sq_dist: Vec<f64>,
        evaluations: usize,
    }

    unsafe extern "C++" {
        include!("taco/cpp/bridge/flann_bridge.h");

        type KdTree;

        /// Builds a kd-tree over packed xyz points (at least one).
        fn kd_tree_new(points: &[f64]) -> Result<UniquePtr<KdTree>>;
        /// Nearest neighbour of every packed xyz query; ties go to the lowest index.
        fn kd_tree_nearest(tree: &KdTree, queries: &[f64]) -> Result<NearestOut>;
        /// The `k` nearest data points of every packed xyz query, k per query, nearest
        /// first, equal distances in ascending index; 1 ≤ k ≤ the number of points.
        fn kd_tree_k_nearest(tree: &KdTree, queries: &[f64], k: usize) -> Result<Vec<u32>>;
        fn flann_version() -> String;

        type NdIndex;

        /// Index over packed row-major points of dimension `dim`; `search`: 0 the exact
        /// single kd-tree, 1 approximate (4 randomized trees seeded with `seed`, 32
        /// checks).
        fn nd_index_new(
            points: &[f64],
            dim: usize,
            search: u8,
            seed: u32,
        ) -> Result<UniquePtr<NdIndex>>;
        /// Nearest data points of every packed query row.
        fn nd_index_nearest(index: &NdIndex, queries: &[f64]) -> Result<NdNearestOut>;
    }
}

pub use bridge::*;

// SAFETY: the tree is immutable after construction and FLANN's `knnSearch` and
// `radiusSearch` are const, allocation-local operations.
unsafe impl Send for bridge::KdTree {}
unsafe impl Sync for bridge::KdTree {}
// SAFETY: as for `KdTree`: built once, then only const searches.
unsafe impl Send for bridge::NdIndex {}
unsafe impl Sync for bridge::NdIndex {}
