//! The pictures of the report: the pattern transfer that `report/pictures/maps_*.png` draws
//! tells a right map from a broken one, a broken map's panel says why it is missing, and a
//! report rewrite draws Fig. 2 from the cache.

mod common;

use std::path::Path;

use taco::io::read_mesh;
use taco::maps::from_text;
use taco::render::{colour_difference, Pattern};

fn map(path: &Path, len: usize, bound: usize) -> Vec<u32> {
    from_text(&std::fs::read(path).unwrap(), len, bound).unwrap()
}

/// The three TOSCA wolves, built into `dir/out`.
fn wolves(dir: &Path) -> Option<std::path::PathBuf> {
    let input = common::linked_tosca(dir, &["wolf"])?;
    let out = dir.join("out");
    let o = common::build(&input, &out, &[]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    Some(out)
}

/// On TACO's wolf0 → wolf1, B's pattern pulled back through the ground truth paints A as
/// TOSCA's identity does (the pattern of the original wolf1 at each remesh vertex's
/// original vertex); a map that swaps the left and right halves of one side does not.
#[test]
fn the_ground_truth_transfers_the_pattern_as_toscas_identity_and_a_swapped_half_does_not() {
    let dir = tempfile::tempdir().unwrap();
    let Some(out) = wolves(dir.path()) else {
        return;
    };
    let tosca_b = common::tosca("wolf1").unwrap();
    let a = read_mesh(&out.join("shapes/wolf0.off")).unwrap();
    let b = read_mesh(&out.join("shapes/wolf1.off")).unwrap();
    let to_orig = map(&out.join("maps/wolf0.to_orig.txt"), a.n_vertices(), 4344);
    let truth = map(
        &out.join("pairs/wolf0/wolf1.txt"),
        a.n_vertices(),
        b.n_vertices(),
    );
    let pattern = Pattern::for_mesh(&tosca_b);
    let reference = pattern.pulled_back(&tosca_b, &to_orig).unwrap();
    let through_truth = pattern.pulled_back(&b, &truth).unwrap();
    // Left–right swap of the half x > mid (the wolf's flanks face ±x).
    let bbox = a.bbox();
    let mid = 0.5 * (bbox.min[0] + bbox.max[0]);
    let mirror = common::mirrored(&a, mid);
    let broken: Vec<u32> = (0..a.n_vertices())
        .map(|v| {
            if a.positions[v][0] > mid {
                truth[mirror[v] as usize]
            } else {
                truth[v]
            }
        })
        .collect();
    let through_broken = pattern.pulled_back(&b, &broken).unwrap();
    let right = colour_difference(&reference, &through_truth);
    let wrong = colour_difference(&reference, &through_broken);
    println!(
        "wolf0 → wolf1 (TACO): mean RGB distance to TOSCA's transfer: ground truth {right:.4}, \
         left–right swapped half {wrong:.4}"
    );
    assert!(right < 0.08, "ground truth {right}");
    assert!(wrong > 0.2, "swapped half {wrong}");
    assert!(wrong > 4.0 * right, "{wrong} vs {right}");
}

/// `taco bench --external` with one map of the wrong length: exit 1 naming the file, and
/// the pictures drawn, that map's panel grey (missing, with its reason), the others drawn;
/// `taco report` draws the same from the cache.
#[test]
fn a_broken_map_leaves_its_panel_missing_and_the_rest_drawn() {
    let dir = tempfile::tempdir().unwrap();
    let Some(out) = wolves(dir.path()) else {
        return;
    };
    let ext = dir.path().join("mine");
    let n_taco = read_mesh(&out.join("shapes/wolf0.off"))
        .unwrap()
        .n_vertices();
    for (dataset, n) in [("tosca", 4344), ("taco", n_taco)] {
        std::fs::create_dir_all(ext.join(dataset).join("wolf0")).unwrap();
        // TOSCA: the identity (the ground truth); TACO: one line short.
        let lines = if dataset == "tosca" { n } else { n - 1 };
        let text: String = (0..lines)
            .map(|i| format!("{}\n", i.min(n_taco - 2)))
            .collect();
        std::fs::write(ext.join(dataset).join("wolf0/wolf1.txt"), text).unwrap();
    }
    let o = common::taco()
        .args([
            "-q",
            "bench",
            "--only",
            "wolf[01]$",
            "--eval-sample",
            "500",
            "--external",
        ])
        .arg(format!("mine={}", ext.display()))
        .arg(&out)
        .output()
        .unwrap();
    let err = common::stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("taco/wolf0/wolf1.txt"), "{err}");
    let pictures = out.join("report/pictures");
    for f in [
        "fig2_wolf.png",
        "fig4_wolf.png",
        "maps_wolf.png",
        "errors_wolf.png",
    ] {
        assert!(pictures.join(f).is_file(), "{f}");
    }
    let (w, h, px) = common::png_pixels(&pictures.join("maps_wolf.png"));
    // Columns: B's pattern, ground truth, mine; rows: TOSCA, TACO.
    let (pw, ph) = (w / 3, h / 2);
    let grey_share = |col: u32, row: u32| {
        let mut grey = 0;
        for y in row * ph + 40..(row + 1) * ph - 10 {
            for x in col * pw + 10..(col + 1) * pw - 10 {
                if px[(y * w + x) as usize] == [224, 224, 224] {
                    grey += 1;
                }
            }
        }
        grey as f64 / ((ph - 50) * (pw - 20)) as f64
    };
    assert!(grey_share(2, 1) > 0.8, "TACO's broken map is drawn grey");
    assert_eq!(grey_share(2, 0), 0.0, "TOSCA's map is drawn");
    // The errors figure: TOSCA's identity is the ground truth, error 0 everywhere (the
    // colour map's first colour, dark violet, green channel near 0); TACO's map is missing.
    let (w, h, px) = common::png_pixels(&pictures.join("errors_wolf.png"));
    let row = (h - 76) / 2; // the colour bar's strip is 76 pixels
    let (mut covered, mut zero, mut grey) = (0, 0, 0);
    for y in 40..row - 10 {
        for x in 10..w - 10 {
            let p = px[(y * w + x) as usize];
            if p != [255, 255, 255] {
                covered += 1;
                zero += usize::from(p[1] < 10);
            }
            let q = px[((y + row) * w + x) as usize];
            grey += usize::from(q == [224, 224, 224]);
        }
    }
    assert!(covered > 5000, "the TOSCA wolf is drawn ({covered} pixels)");
    assert!(
        zero as f64 > 0.8 * covered as f64,
        "{zero} of {covered} at error 0"
    );
    assert!(
        grey as f64 > 0.8 * ((row - 50) * (w - 20)) as f64,
        "TACO's panel is grey"
    );
    let summary = std::fs::read_to_string(out.join("report/summary.md")).unwrap();
    assert!(summary.contains("(pictures/maps_wolf.png)"), "{summary}");
    // `taco report` redraws from the cache: the same picture, the same failure, exit 1.
    let before = std::fs::read(pictures.join("maps_wolf.png")).unwrap();
    std::fs::remove_dir_all(&pictures).unwrap();
    let o = common::taco()
        .args(["-q", "report"])
        .arg(&out)
        .output()
        .unwrap();
    let err = common::stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("taco/wolf0/wolf1.txt"), "{err}");
    assert_eq!(
        std::fs::read(pictures.join("maps_wolf.png")).unwrap(),
        before
    );
    // Fig. 2 remeshes in steps once; a rewrite takes it from OUT/cache/pictures/: a cached
    // picture swapped for other bytes (with their digest) is what the report shows, and one
    // that fails its digest is drawn again.
    let fig2 = std::fs::read(pictures.join("fig2_wolf.png")).unwrap();
    let cached = out.join("cache/pictures/fig2_wolf.png");
    assert_eq!(std::fs::read(&cached).unwrap(), fig2);
    let record_path = out.join("cache/pictures/fig2_wolf.json");
    let mut record: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&record_path).unwrap()).unwrap();
    let other = std::fs::read(pictures.join("fig4_wolf.png")).unwrap();
    std::fs::write(&cached, &other).unwrap();
    record["value"]["png_sha256"] = taco::io::sha256_hex(&other).into();
    std::fs::write(&record_path, serde_json::to_vec(&record).unwrap()).unwrap();
    let report = || {
        let o = common::taco()
            .args(["-q", "report"])
            .arg(&out)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(1), "{}", common::stderr(&o));
    };
    report();
    assert_eq!(
        std::fs::read(pictures.join("fig2_wolf.png")).unwrap(),
        other
    );
    std::fs::write(&cached, b"not the picture").unwrap();
    report();
    assert_eq!(std::fs::read(pictures.join("fig2_wolf.png")).unwrap(), fig2);
    assert_eq!(std::fs::read(&cached).unwrap(), fig2);
    // Under another key (another remesh, other parameters, …) it is drawn again too.
    std::fs::write(&cached, &other).unwrap();
    record["key"] = "another key".into();
    std::fs::write(&record_path, serde_json::to_vec(&record).unwrap()).unwrap();
    report();
    assert_eq!(std::fs::read(pictures.join("fig2_wolf.png")).unwrap(), fig2);
    // --open prints the page's file URL, percent-encoded.
    let spaced = dir.path().join("a report");
    std::fs::rename(&out, &spaced).unwrap();
    let o = common::taco()
        .args(["-q", "report", "--open"])
        .arg(&spaced)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", common::stderr(&o));
    let printed = String::from_utf8(o.stdout).unwrap();
    let canonical = std::fs::canonicalize(spaced.join("report/index.html")).unwrap();
    let expected = format!("file://{}", canonical.display()).replace(' ', "%20");
    assert_eq!(printed.trim(), expected);
    // The external maps moved away since they were scored: `taco report` says so (here
    // they were the only maps: nothing is left to report, a fatal error).
    std::fs::rename(&ext, dir.path().join("mine-moved")).unwrap();
    let o = common::taco()
        .args(["-q", "report"])
        .arg(&spaced)
        .output()
        .unwrap();
    let err = common::stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("mine: external maps") && err.contains("no longer a folder"),
        "{err}"
    );
    // Not a build folder: a fatal error naming it.
    let o = common::taco()
        .args(["report"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(
        common::stderr(&o).contains("is not a build folder"),
        "{}",
        common::stderr(&o)
    );
}
