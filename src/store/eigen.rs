//! The eigenbasis cache of a build folder, `OUT/cache/eigen/`: per shape the eigenbases of
//! the original and its remesh (unit area of the original for both; settings of
//! [`EigenSettings`]), each as `NAME.{orig,remesh}.npz` (and `NAME.part.npz`, the part of
//! a `partial` track; `NAME.points.npz`, the point-cloud Laplacian's basis of a
//! `pointcloud` track's cloud, [`crate::pointcloud`] with its defaults) (the format of `taco spectrum -o`)
//! with a JSON record beside it (its key, the `.npz` sha256, eigenvalues, solver checks).
//! Every stage that needs an eigenbasis asks it here: `taco eval` (Fig. 5, Fig. 7),
//! `taco match` (FMaps, ZoomOut) and ReMatching's low-resolution bases.

use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};

use super::cache::{key, Cache};
use super::folder::{BuildFolder, Dataset};
use crate::io::{read_mesh, read_points};
use crate::mesh::Mesh;
use crate::pointcloud::{self, PointCloudOptions};
use crate::spectral::{
    offset_differences, EigenChecks, EigenSettings, Eigenbasis, Laplacian, OffsetDifferences,
};

/// What the cache records beside one mesh's eigenbasis.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct EigenRecord {
    pub npz_sha256: String,
    /// Unit-area eigenvalues, ascending.
    pub values: Vec<f64>,
    pub checks: EigenChecks,
    /// Total area in the mesh's own units.
    pub area: f64,
}

/// Per shape: the spectral-offset differences of the remesh against the original.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ShapeSpectral {
    pub name: String,
    pub class: String,
    pub offsets: OffsetDifferences,
    /// area(M̂) / area(M).
    pub area_ratio: f64,
    pub original: EigenRecord,
    pub remesh: EigenRecord,
}

/// The inputs of one shape, read and checked against the manifest by the caller.
pub struct ShapeInputs<'a> {
    pub name: &'a str,
    pub class: &'a str,
    pub original_sha: &'a str,
    pub remesh_sha: &'a str,
    pub original: &'a dyn Fn() -> Result<Mesh>,
    pub remesh: &'a dyn Fn() -> Result<Mesh>,
}

/// The eigenbasis cache of one build folder, with the settings every basis is computed with.
pub struct EigenCache<'a> {
    pub cache: &'a Cache,
    pub settings: &'a EigenSettings,
    /// The code fingerprint (`Versions::source`).
    pub source: &'a str,
    /// Compute the eigenbases the cache lacks (else: only what is cached).
    pub compute: bool,
}

impl EigenCache<'_> {
    fn settings_text(&self) -> String {
        serde_json::to_string(self.settings).expect("settings serialise")
    }

    /// The eigenbasis record of one mesh, from the cache or computed (and cached).
    pub fn eigenbasis(
        &self,
        stem: &str,
        key: &str,
        mesh: &dyn Fn() -> Result<Mesh>,
        area_of_original: Option<f64>,
    ) -> Result<Option<EigenRecord>> {
        self.cached_or_computed(stem, key, &|| {
            let mesh = mesh()?;
            let area = mesh.area();
            let scale = 1.0 / area_of_original.unwrap_or(area);
            Ok((Laplacian::new(&mesh, self.settings.mass, scale), area))
        })
    }

    /// The eigenbasis record under `stem`, from the cache, or computed from `laplacian`
    /// (the operators at unit area of the original, and the surface's area in its own
    /// units) and cached.
    fn cached_or_computed(
        &self,
        stem: &str,
        key: &str,
        laplacian: &dyn Fn() -> Result<(Laplacian, f64)>,
    ) -> Result<Option<EigenRecord>> {
        let json = format!("eigen/{stem}.json");
        if let Some(r) = self.cache.get::<EigenRecord>(&json, key) {
            if self.cache.path(&format!("eigen/{stem}.npz")).exists() {
                return Ok(Some(r));
            }
        }
        if !self.compute {
            return Ok(None);
        }
        let (lap, area) = laplacian()?;
        let basis = Eigenbasis::compute(&lap, self.settings)?;
        tracing::debug!(
            "{stem}: {} eigenpairs in {:.2} s",
            basis.k(),
            basis.checks.seconds
        );
        let bytes = basis.npz_bytes(&lap.stiffness)?;
        let record = EigenRecord {
            npz_sha256: self
                .cache
                .write_companion(&format!("eigen/{stem}.npz"), &bytes)?,
            values: basis.values,
            checks: basis.checks,
            area,
        };
        self.cache.put(&json, key, &record)?;
        Ok(Some(record))
    }

    /// Loads a cached eigenbasis, checking its digest.
    pub fn load(&self, stem: &str, record: &EigenRecord) -> Result<Eigenbasis> {
        let rel = format!("eigen/{stem}.npz");
        let bytes = self.cache.read_companion(&rel, &record.npz_sha256)?;
        Eigenbasis::from_npz(&bytes).with_context(|| self.cache.path(&rel).display().to_string())
    }

    /// The spectral stage of one shape: both eigenbases, then the offset differences
    /// (`None` when not computing and not cached).
    pub fn shape(&self, s: &ShapeInputs) -> Result<Option<ShapeSpectral>> {
        let settings = self.settings_text();
        let korig = key(&["eigen original", s.original_sha, &settings, self.source]);
        let Some(original) =
            self.eigenbasis(&format!("{}.orig", s.name), &korig, s.original, None)?
        else {
            return Ok(None);
        };
        let kremesh = key(&[
            "eigen remesh",
            s.remesh_sha,
            s.original_sha,
            &settings,
            self.source,
        ]);
        let Some(remesh) = self.eigenbasis(
            &format!("{}.remesh", s.name),
            &kremesh,
            s.remesh,
            Some(original.area),
        )?
        else {
            return Ok(None);
        };
        Ok(Some(ShapeSpectral {
            name: s.name.to_string(),
            class: s.class.to_string(),
            offsets: offset_differences(&original.values, &remesh.values),
            area_ratio: remesh.area / original.area,
            original,
            remesh,
        }))
    }

    /// The eigenbasis of a shape of `build` in `dataset` and the area it was computed at,
    /// in the original's units (1 for TOSCA; area(M̂)/area(M) for TACO, area(Ã)/area(M)
    /// for PARTIAL, the cloud's total mass for POINTS: every basis is computed at the
    /// original's unit area); computed and cached when missing and [`EigenCache::compute`]
    /// is set.
    pub fn build_shape(
        &self,
        build: &BuildFolder,
        dataset: Dataset,
        name: &str,
    ) -> Result<(Eigenbasis, f64)> {
        if dataset == Dataset::Mixed {
            bail!("{name}: MIXED pairs take their shapes' eigenbases from TOSCA and TACO");
        }
        let r = build.record(name)?;
        let (orig_path, orig_sha) = build.mesh_file(Dataset::Tosca, name)?;
        let read_orig = || -> Result<Mesh> { Ok(read_mesh(&orig_path)?) };
        // A track's derived data needs the original's area only, not its eigenbasis.
        let derived = |stem: String, kind: &str, data_sha: &str| {
            let orig_area = read_orig()?.area();
            let k = key(&[
                kind,
                data_sha,
                &orig_sha,
                &self.settings_text(),
                self.source,
            ]);
            Ok::<_, anyhow::Error>((stem, k, orig_area))
        };
        let (stem, record, area) = match dataset {
            Dataset::Partial => {
                let (part_path, part_sha) = build.mesh_file(Dataset::Partial, name)?;
                let read_part = || -> Result<Mesh> { Ok(read_mesh(&part_path)?) };
                let (stem, k, orig_area) =
                    derived(format!("{name}.part"), "eigen part", &part_sha)?;
                let record = self
                    .eigenbasis(&stem, &k, &read_part, Some(orig_area))?
                    .context("eigenbasis not computed")?;
                let area = record.area / orig_area;
                (stem, record, area)
            }
            Dataset::Points => {
                let (cloud_path, cloud_sha) = build.mesh_file(Dataset::Points, name)?;
                let options = PointCloudOptions::default();
                let kind = format!("eigen points {options:?}");
                let (stem, k, orig_area) = derived(format!("{name}.points"), &kind, &cloud_sha)?;
                let record = self
                    .cached_or_computed(&stem, &k, &|| {
                        let cloud = read_points(&cloud_path)?;
                        let lap =
                            pointcloud::laplacian(&cloud.positions, &options, 1.0 / orig_area)
                                .with_context(|| format!("point-cloud Laplacian of {name}"))?;
                        let area = lap.mass.row_sums().iter().sum::<f64>() * orig_area;
                        Ok((lap, area))
                    })?
                    .context("eigenbasis not computed")?;
                let area = record.area / orig_area;
                (stem, record, area)
            }
            _ => {
                let (remesh_path, remesh_sha) = build.mesh_file(Dataset::Taco, name)?;
                let read_remesh = || -> Result<Mesh> { Ok(read_mesh(&remesh_path)?) };
                let s = self
                    .shape(&ShapeInputs {
                        name,
                        class: &r.class,
                        original_sha: &orig_sha,
                        remesh_sha: &remesh_sha,
                        original: &read_orig,
                        remesh: &read_remesh,
                    })?
                    .context("eigenbases not computed")?;
                match dataset {
                    Dataset::Tosca => (format!("{name}.orig"), s.original, 1.0),
                    _ => (format!("{name}.remesh"), s.remesh, s.area_ratio),
                }
            }
        };
        Ok((self.load(&stem, &record)?, area))
    }
}
