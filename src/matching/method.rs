//! The matching methods behind one trait ([`Matcher`]): per-shape preparation, one pair's
//! map, and the settings each method's maps depend on. `taco match` ([`super::run`]) and
//! the C API drive every method through it; [`MatchSettings`] is the single source of the
//! defaults and the validation of the command line and the C API.

use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};
use serde_json::json;

use super::fmaps::{fmaps_cached, FmapsResult, FmapsSettings, FmapsShape};
use super::landmarks::Landmarks;
use super::rematching::{match_reduced, LowShape, RematchingSettings};
use super::scalable::{reduce, ScalableSettings};
use super::zoomout::{zoomout, ZoomOutSettings};
use super::{p2p_from_fmap, SpectralShape};
use crate::mesh::Mesh;
use crate::nn::NnSearch;
use crate::spectral::{EigenSettings, Eigenbasis};
use crate::store::cache::Cache;

#[derive(
    Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize, clap::ValueEnum,
)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// Nogneng–Ovsjanikov 2017 functional maps (descriptor commutativity), no ICP.
    Fmaps,
    /// ZoomOut from the FMaps map.
    Zoomout,
    /// ReMatching: FMaps + ZoomOut between low-resolution remeshes (`taco lowres`), the
    /// dense map through the extended bases.
    Rematching,
    /// Scalable FMaps: FMaps + ZoomOut on the reduced basis of sampled hat functions, the
    /// dense map through U Φ̄.
    Scalable,
}

impl Method {
    /// Table 1's order.
    pub const ALL: [Method; 4] = [
        Method::Fmaps,
        Method::Zoomout,
        Method::Scalable,
        Method::Rematching,
    ];

    /// The position of the method named `name` in Table 1 (other names after them,
    /// alphabetically): the order of the report's rows and of Fig. 8's legend.
    pub fn table_order(name: &str) -> (usize, &str) {
        let rank = Method::ALL.iter().position(|m| m.name() == name);
        (rank.unwrap_or(Method::ALL.len()), name)
    }

    /// Whether the method needs a triangle mesh (Scalable FMaps samples hat functions on
    /// triangles, ReMatching remeshes): not for POINTS pairs.
    pub fn needs_faces(self) -> bool {
        matches!(self, Method::Scalable | Method::Rematching)
    }

    pub fn name(self) -> &'static str {
        match self {
            Method::Fmaps => "fmaps",
            Method::Zoomout => "zoomout",
            Method::Rematching => "rematching",
            Method::Scalable => "scalable",
        }
    }
}

/// Parameters of every method (the defaults of `docs/matching.md`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MatchSettings {
    /// Landmark pairs (geodesic FPS on the class's first pose; 0: none).
    pub landmarks: usize,
    pub nn: NnSearch,
    /// Seed of the randomized trees of `--nn approx`.
    pub seed: u32,
    pub fmaps: FmapsSettings,
    pub zoomout: ZoomOutSettings,
    /// Records written before a method existed read with its defaults.
    #[serde(default)]
    pub rematching: RematchingSettings,
    #[serde(default)]
    pub scalable: ScalableSettings,
}

impl Default for MatchSettings {
    fn default() -> Self {
        MatchSettings {
            landmarks: 5,
            nn: NnSearch::Exact,
            seed: 0,
            fmaps: FmapsSettings::default(),
            zoomout: ZoomOutSettings::default(),
            rematching: RematchingSettings::default(),
            scalable: ScalableSettings::default(),
        }
    }
}

impl MatchSettings {
    /// Every value in its range; the error names the setting by its command-line option.
    pub fn validate(&self) -> Result<()> {
        let basis = EigenSettings::default().k;
        let d = &self.fmaps.descriptors;
        if !(2..=basis).contains(&d.k) {
            bail!("--k {}: the functional map size must be 2 to {basis}", d.k);
        }
        if d.energies == 0 || d.step == 0 {
            bail!(
                "--energies {} --descriptor-step {}: both must be at least 1",
                d.energies,
                d.step
            );
        }
        for (name, w) in [
            ("w-descr", self.fmaps.w_descr),
            ("w-lap", self.fmaps.w_lap),
            ("w-dcomm", self.fmaps.w_dcomm),
        ] {
            if !(w.is_finite() && w >= 0.0) {
                bail!("--{name} {w}: a weight must be a finite number >= 0");
            }
        }
        let z = &self.zoomout;
        if z.k_init == 0 || z.k_final > basis || z.k_init > z.k_final || z.step == 0 {
            bail!(
                "--zoomout-from {} --zoomout-to {} --zoomout-step {}: sizes must satisfy \
                 1 <= from <= to <= {basis} with a step of at least 1",
                z.k_init,
                z.k_final,
                z.step
            );
        }
        if self.rematching.samples < 4 {
            bail!(
                "--lowres-samples {}: the low-resolution remesher needs at least 4",
                self.rematching.samples
            );
        }
        let s = &self.scalable;
        if s.samples <= basis {
            bail!(
                "--scalable-samples {}: the reduced basis needs more than {basis} samples",
                s.samples
            );
        }
        if !(s.dist_ratio.is_finite() && s.dist_ratio > 0.0) {
            bail!(
                "--dist-ratio {}: it must be a finite number > 0",
                s.dist_ratio
            );
        }
        Ok(())
    }
}

/// How the L-BFGS of FMaps ended.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Optimisation {
    pub energy: f64,
    pub iterations: u64,
    pub termination: String,
}

impl Optimisation {
    fn of(r: FmapsResult) -> Optimisation {
        Optimisation {
            energy: r.energy,
            iterations: r.iterations,
            termination: r.termination,
        }
    }
}

/// A pair's map (per vertex of A, the 0-based vertex of B) and how FMaps ended in it.
pub struct Matched {
    pub map: Vec<u32>,
    pub optimisation: Option<Optimisation>,
}

/// What a method's per-shape work reads: the mesh, its cached eigenbasis, a cache for its
/// own derived files.
pub trait ShapeSource: Sync {
    /// The shape in errors (`wolf0 (taco)`).
    fn label(&self) -> String;
    fn mesh(&self) -> Result<Mesh>;
    /// The unit-area eigenbasis ([`EigenSettings::default`]) and the shape's area.
    fn eigenbasis(&self) -> Result<(Eigenbasis, f64)>;
    /// The cache of derived per-shape files, the shape's stem in it (`DATASET/NAME`) and
    /// the source fingerprint of the keys; `None` outside a build folder.
    fn cache(&self) -> Option<(&Cache, String, &str)>;
}

/// One matching method.
pub trait Matcher: Sync {
    /// A shape made ready for the method.
    type Shape: Send + Sync;

    fn method(&self) -> Method;
    /// The settings this method's maps depend on: its cache key holds these only.
    fn used_settings(&self, s: &MatchSettings) -> serde_json::Value;
    /// The per-shape work, done once per shape.
    fn prepare(&self, s: &MatchSettings, shape: &dyn ShapeSource) -> Result<Self::Shape>;
    /// The map A → B. `start`: for a method that refines another's map
    /// ([`Matcher::starts_from`]), that map when the caller has it (else computed here);
    /// others ignore it.
    fn match_pair(
        &self,
        s: &MatchSettings,
        a: &Self::Shape,
        b: &Self::Shape,
        landmarks: &Landmarks,
        start: Option<&[u32]>,
    ) -> Result<Matched>;
    /// The method whose map this one refines (ZoomOut: FMaps), so that a caller can keep
    /// and reuse that map.
    fn starts_from(&self) -> Option<&dyn Matcher<Shape = Self::Shape>> {
        None
    }
}

fn common(s: &MatchSettings) -> serde_json::Value {
    json!({ "landmarks": s.landmarks, "nn": s.nn, "seed": s.seed, "fmaps": s.fmaps })
}

fn dense(shape: &dyn ShapeSource) -> Result<SpectralShape> {
    shape
        .eigenbasis()
        .and_then(|(basis, area)| SpectralShape::from_eigenbasis(basis, area))
        .with_context(|| format!("eigenbasis of {}", shape.label()))
}

/// Nogneng–Ovsjanikov 2017 functional maps, then the nearest-neighbour conversion.
pub struct Fmaps;

impl Matcher for Fmaps {
    type Shape = FmapsShape;
    fn method(&self) -> Method {
        Method::Fmaps
    }
    fn used_settings(&self, s: &MatchSettings) -> serde_json::Value {
        common(s)
    }
    fn prepare(&self, _: &MatchSettings, shape: &dyn ShapeSource) -> Result<FmapsShape> {
        dense(shape).map(FmapsShape::new)
    }
    fn match_pair(
        &self,
        s: &MatchSettings,
        a: &FmapsShape,
        b: &FmapsShape,
        lm: &Landmarks,
        _: Option<&[u32]>,
    ) -> Result<Matched> {
        let r = fmaps_cached(a, b, &lm.source, &lm.target, &s.fmaps)?;
        let map = p2p_from_fmap(&r.c, &a.spectral, &b.spectral, s.nn, s.seed, None)?;
        Ok(Matched {
            map,
            optimisation: Some(Optimisation::of(r)),
        })
    }
}

/// ZoomOut from FMaps' map.
pub struct Zoomout;

impl Matcher for Zoomout {
    type Shape = FmapsShape;
    fn method(&self) -> Method {
        Method::Zoomout
    }
    fn used_settings(&self, s: &MatchSettings) -> serde_json::Value {
        let mut v = common(s);
        v["zoomout"] = json!(s.zoomout);
        v
    }
    fn prepare(&self, _: &MatchSettings, shape: &dyn ShapeSource) -> Result<FmapsShape> {
        dense(shape).map(FmapsShape::new)
    }
    fn match_pair(
        &self,
        s: &MatchSettings,
        a: &FmapsShape,
        b: &FmapsShape,
        lm: &Landmarks,
        start: Option<&[u32]>,
    ) -> Result<Matched> {
        let fmaps_map;
        let t0 = match start {
            Some(t) => t,
            None => {
                fmaps_map = Fmaps.match_pair(s, a, b, lm, None)?.map;
                &fmaps_map
            }
        };
        Ok(Matched {
            map: zoomout(t0, &a.spectral, &b.spectral, &s.zoomout, s.nn, s.seed)?,
            optimisation: None,
        })
    }
    fn starts_from(&self) -> Option<&dyn Matcher<Shape = FmapsShape>> {
        Some(&Fmaps)
    }
}

/// ReMatching: FMaps + ZoomOut between low-resolution remeshes.
pub struct Rematching;

impl Matcher for Rematching {
    type Shape = LowShape;
    fn method(&self) -> Method {
        Method::Rematching
    }
    fn used_settings(&self, s: &MatchSettings) -> serde_json::Value {
        let mut v = common(s);
        v["zoomout"] = json!(s.zoomout);
        v["rematching"] = json!(s.rematching);
        v
    }
    fn prepare(&self, s: &MatchSettings, shape: &dyn ShapeSource) -> Result<LowShape> {
        let Some((cache, stem, source)) = shape.cache() else {
            bail!(
                "ReMatching caches its low-resolution eigenbases in a build folder; {} has none",
                shape.label()
            );
        };
        LowShape::new(&shape.mesh()?, &stem, &s.rematching, cache, source)
            .with_context(|| format!("low-resolution shape of {}", shape.label()))
    }
    fn match_pair(
        &self,
        s: &MatchSettings,
        a: &LowShape,
        b: &LowShape,
        lm: &Landmarks,
        _: Option<&[u32]>,
    ) -> Result<Matched> {
        reduced(s, a, b, lm, 0)
    }
}

/// Scalable FMaps: FMaps + ZoomOut on the reduced basis of sampled hat functions.
pub struct Scalable;

impl Matcher for Scalable {
    type Shape = LowShape;
    fn method(&self) -> Method {
        Method::Scalable
    }
    fn used_settings(&self, s: &MatchSettings) -> serde_json::Value {
        let mut v = common(s);
        v["zoomout"] = json!(s.zoomout);
        v["scalable"] = json!(s.scalable);
        v
    }
    fn prepare(&self, s: &MatchSettings, shape: &dyn ShapeSource) -> Result<LowShape> {
        let mesh = shape.mesh()?;
        reduce(&mesh, &s.scalable)
            .and_then(|r| r.into_low_shape(&mesh))
            .with_context(|| format!("reduced basis of {}", shape.label()))
    }
    fn match_pair(
        &self,
        s: &MatchSettings,
        a: &LowShape,
        b: &LowShape,
        lm: &Landmarks,
        _: Option<&[u32]>,
    ) -> Result<Matched> {
        reduced(s, a, b, lm, s.scalable.dense_iterations)
    }
}

fn reduced(
    s: &MatchSettings,
    a: &LowShape,
    b: &LowShape,
    lm: &Landmarks,
    dense_iterations: usize,
) -> Result<Matched> {
    let (map, r) = match_reduced(
        a,
        b,
        &lm.source,
        &lm.target,
        &s.fmaps,
        &s.zoomout,
        dense_iterations,
        s.nn,
        s.seed,
    )?;
    Ok(Matched {
        map,
        optimisation: Some(Optimisation::of(r)),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_bad_values_are_named() {
        MatchSettings::default().validate().unwrap();
        let mut s = MatchSettings::default();
        s.zoomout.k_init = 60;
        s.zoomout.k_final = 50;
        let e = s.validate().unwrap_err().to_string();
        assert!(e.contains("--zoomout-from 60 --zoomout-to 50"), "{e}");
        let mut s = MatchSettings::default();
        s.fmaps.w_lap = f64::NAN;
        assert!(s
            .validate()
            .unwrap_err()
            .to_string()
            .contains("--w-lap NaN"));
        let mut s = MatchSettings::default();
        s.scalable.samples = 101;
        assert!(s
            .validate()
            .unwrap_err()
            .to_string()
            .contains("--scalable-samples 101"));
    }

    #[test]
    fn each_method_keys_on_its_own_settings() {
        let base = MatchSettings::default();
        let mut other = base.clone();
        other.scalable.samples = 1234;
        other.rematching.samples = 999;
        other.zoomout.step = 10;
        assert_eq!(Fmaps.used_settings(&base), Fmaps.used_settings(&other));
        assert_ne!(Zoomout.used_settings(&base), Zoomout.used_settings(&other));
        let mut only_scalable = base.clone();
        only_scalable.scalable.samples = 1234;
        assert_eq!(
            Rematching.used_settings(&base),
            Rematching.used_settings(&only_scalable)
        );
        assert_ne!(
            Scalable.used_settings(&base),
            Scalable.used_settings(&only_scalable)
        );
    }
}
