//! ZoomOut (Melzi et al. 2019; pyFM's `mesh_zoomout_refine_p2p`; the doc's §3): from a
//! vertex map T₀, C_{k₀} = fmap of T₀; then repeatedly T = p2p of C_k and C_{k+step} = fmap
//! of T, up to k_final, and the final T from C_{k_final}: one nearest-neighbour query per
//! size k₀, k₀ + step, …, k_final.

use anyhow::{bail, Result};
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use super::{fmap_from_p2p, p2p_from_fmap, SpectralShape};
use crate::nn::NnSearch;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ZoomOutSettings {
    pub k_init: usize,
    pub k_final: usize,
    pub step: usize,
}

impl Default for ZoomOutSettings {
    fn default() -> Self {
        ZoomOutSettings {
            k_init: 20,
            k_final: 100,
            step: 5,
        }
    }
}

/// The ZoomOut refinement of the vertex map `t0` (A → B).
pub fn zoomout(
    t0: &[u32],
    a: &SpectralShape,
    b: &SpectralShape,
    s: &ZoomOutSettings,
    nn: NnSearch,
    seed: u32,
) -> Result<Vec<u32>> {
    let (c, last) = zoomout_steps(t0, a, b, s, nn, seed)?;
    p2p_from_fmap(&c, a, b, nn, seed, Some(&last))
}

/// ZoomOut's last functional map C_{k_final} (its vertex map is [`zoomout`]'s result) and
/// the vertex map it was computed from (`t0` when k_init = k_final).
pub fn zoomout_steps(
    t0: &[u32],
    a: &SpectralShape,
    b: &SpectralShape,
    s: &ZoomOutSettings,
    nn: NnSearch,
    seed: u32,
) -> Result<(DMatrix<f64>, Vec<u32>)> {
    if s.step == 0 || s.k_init == 0 || s.k_init > s.k_final {
        bail!(
            "ZoomOut sizes {} → {} step {} do not make a schedule",
            s.k_init,
            s.k_final,
            s.step
        );
    }
    a.require(s.k_final)?;
    b.require(s.k_final)?;
    let mut k = s.k_init;
    let mut t = t0.to_vec();
    let mut c = fmap_from_p2p(&t, a, b, k, k);
    while k < s.k_final {
        // Each step's map starts its search from the previous one's.
        t = p2p_from_fmap(&c, a, b, nn, seed, Some(&t))?;
        k = (k + s.step).min(s.k_final);
        let started = std::time::Instant::now();
        c = fmap_from_p2p(&t, a, b, k, k);
        tracing::trace!(
            k,
            seconds = started.elapsed().as_secs_f64(),
            "fmap from p2p"
        );
    }
    Ok((c, t))
}
