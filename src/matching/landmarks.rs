//! Landmarks of FMaps' descriptors: geodesic farthest points on a class's first TOSCA
//! pose, carried to each pair of either dataset.

use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};

use crate::geodesics::HeatGeodesics;
use crate::store::folder::{numeric_order, BuildFolder, Dataset, Pair};

/// The landmarks of one pair: vertex `source[i]` of A corresponds to `target[i]` of B.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Landmarks {
    pub source: Vec<u32>,
    pub target: Vec<u32>,
}

/// The landmarks of a pair from its class's landmarks ([`class_landmarks`]): the same
/// indices on TOSCA; on TACO the remesh vertex nearest to each (π_MM̂) on A, and its
/// ground-truth image on B; on MIXED the indices on A and their ground-truth images on B̂;
/// on PARTIAL TACO's landmarks that the cut kept, as vertices of the part; on POINTS the
/// point nearest to each of TACO's landmarks.
pub fn pair_landmarks(
    build: &BuildFolder,
    dataset: Dataset,
    pair: &Pair,
    class_landmarks: &[u32],
    ground_truth: &[u32],
) -> Result<Landmarks> {
    Ok(match dataset {
        Dataset::Tosca => Landmarks {
            source: class_landmarks.to_vec(),
            target: class_landmarks.to_vec(),
        },
        Dataset::Taco => {
            let from_orig = build.from_orig(&pair.source)?;
            let source: Vec<u32> = class_landmarks
                .iter()
                .map(|&l| from_orig[l as usize])
                .collect();
            let target = source.iter().map(|&v| ground_truth[v as usize]).collect();
            Landmarks { source, target }
        }
        Dataset::Partial | Dataset::Points => {
            // The class's landmarks on A's remesh as vertices of the derived data: those
            // the cut kept (PARTIAL), or each one's nearest point (POINTS).
            let from_orig = build.from_orig(&pair.source)?;
            let on_remesh = class_landmarks.iter().map(|&l| from_orig[l as usize]);
            let source: Vec<u32> = if dataset == Dataset::Partial {
                let to_remesh = build.to_remesh(dataset, &pair.source)?;
                on_remesh
                    .filter_map(|v| to_remesh.binary_search(&v).ok())
                    .map(|i| i as u32)
                    .collect()
            } else {
                let from_remesh = build.from_remesh(&pair.source)?;
                on_remesh.map(|v| from_remesh[v as usize]).collect()
            };
            let target = source.iter().map(|&v| ground_truth[v as usize]).collect();
            Landmarks { source, target }
        }
        Dataset::Mixed => Landmarks {
            source: class_landmarks.to_vec(),
            target: class_landmarks
                .iter()
                .map(|&v| ground_truth[v as usize])
                .collect(),
        },
    })
}

/// The landmarks of a class: `count` geodesic farthest-point samples (first sample vertex
/// 0, heat-method distances with t = h_rms², ties to the lowest index) on the class's first
/// original pose in numeric order.
pub fn class_landmarks(build: &BuildFolder, class: &str, count: usize) -> Result<Vec<u32>> {
    if count == 0 {
        return Ok(Vec::new());
    }
    let c = build
        .manifest
        .classes
        .iter()
        .find(|c| c.name == class)
        .with_context(|| format!("{class}: not a class of this build"))?;
    let first = c
        .shapes
        .iter()
        .min_by_key(|n| numeric_order(n))
        .with_context(|| format!("{class}: no shapes"))?;
    let mesh = build
        .mesh(Dataset::Tosca, first)
        .with_context(|| format!("landmarks of {class}"))?;
    HeatGeodesics::new(&mesh, 1.0)
        .and_then(|h| h.farthest_points(count))
        .with_context(|| format!("landmarks of {class}"))
}
