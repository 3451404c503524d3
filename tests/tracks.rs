//! The challenge tracks of `taco build --track` (docs/tracks.md): each one's known answer.

mod common;

use std::path::{Path, PathBuf};

use common::{build, build_files, finger_input, manifest_sans_timings, read_map, stderr};
use taco::manifest::Manifest;
use taco::track::Track;

#[test]
fn unknown_tracks_and_bad_parameters_are_usage_errors_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let input = finger_input(dir.path());
    let out = dir.path().join("out");
    for (args, says) in [
        (
            vec!["--track", "noisy"],
            "the tracks are paper, strong, resolution",
        ),
        (
            vec!["--track", "resolution:min=5"],
            "min=5 is outside [0.1, 4]",
        ),
        (
            vec!["--track", "resolution:k=2"],
            "track resolution has no parameter 'k'",
        ),
        (
            vec!["--track", "strong", "--iterations", "2"],
            "track strong sets LS3 Loop",
        ),
        (
            vec!["--track", "resolution", "--target-faces", "100"],
            "track resolution sets the QECD target",
        ),
        (
            vec!["--track", "resolution", "--no-decimate"],
            "track resolution decimates",
        ),
        (
            vec!["--track", "noise:sigma=-0.1"],
            "sigma=-0.1 is outside [0, 2]",
        ),
        (
            vec!["--track", "noise:sigma=x"],
            "sigma=x is not a finite number",
        ),
        (
            vec!["--track", "partial:keep=0"],
            "keep=0 is outside (0, 1]",
        ),
        (
            vec!["--track", "partial:keep=1.5"],
            "keep=1.5 is outside (0, 1]",
        ),
    ] {
        let o = build(&input, &out, &args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(says), "{args:?}: {}", stderr(&o));
        assert!(!out.exists(), "{args:?} wrote {}", out.display());
    }
    // taco slurm checks the build's options before writing any script.
    let o = common::taco()
        .arg("slurm")
        .arg(&input)
        .arg("-o")
        .arg(&out)
        .args([
            "--shards",
            "2",
            "--",
            "--track",
            "strong",
            "--iterations",
            "2",
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("track strong sets LS3 Loop"),
        "{}",
        stderr(&o)
    );
    assert!(!out.exists());
}

#[test]
fn resolution_at_factor_one_is_the_plain_build_and_strong_is_the_strong_preset() {
    let dir = tempfile::tempdir().unwrap();
    let input = finger_input(dir.path());
    let (plain, one) = (dir.path().join("plain"), dir.path().join("one"));
    assert!(build(&input, &plain, &[]).status.success());
    let o = build(&input, &one, &["--track", "resolution:min=1,max=1"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(build_files(&plain), build_files(&one));
    assert_eq!(
        Manifest::read(&one).unwrap().track,
        Track::Resolution {
            min: 1.0,
            max: 1.0,
            seed: 0
        }
    );

    let (preset, track) = (dir.path().join("preset"), dir.path().join("track"));
    assert!(build(&input, &preset, &["--preset", "strong"])
        .status
        .success());
    assert!(build(&input, &track, &["--track", "strong"])
        .status
        .success());
    assert_eq!(build_files(&preset), build_files(&track));
    let (mut a, mut b) = (
        manifest_sans_timings(&preset),
        manifest_sans_timings(&track),
    );
    assert_eq!(b["track"]["name"], "strong");
    b.as_object_mut().unwrap().remove("track");
    a.as_object_mut().unwrap().remove("versions");
    b.as_object_mut().unwrap().remove("versions");
    assert_eq!(a, b);
}

/// Each pose at its own size: the face count QECD reached is the drawn factor × the
/// original's (within QECD's last collapse), through full Loop iterations where LS3 Loop
/// leaves fewer faces, the draw does not depend on what else is
/// built, and the ground truth is still the composition π_B̂B ∘ π_AB ∘ π_ÂA.
#[test]
fn resolution_draws_each_pose_its_own_size_and_composes_the_ground_truth() {
    let dir = tempfile::tempdir().unwrap();
    let input = finger_input(dir.path());
    let out = dir.path().join("out");
    let spec = "resolution:min=0.5,max=2,seed=3";
    // LS3 Loop splits no edge (none is longer than the diagonal): every pose drawn above
    // ×1 needs the full Loop iterations.
    let args = ["--track", spec, "--threshold", "100%"];
    let o = build(&input, &out, &args);
    assert!(o.status.success(), "{}", stderr(&o));
    let track: Track = spec.parse().unwrap();
    let m = Manifest::read(&out).unwrap();
    assert_eq!(m.track, track);
    let mut counts = Vec::new();
    for s in &m.shapes {
        let factor = track.resolution_factor(&s.name);
        assert!((0.5..2.0).contains(&factor), "{}: {factor}", s.name);
        let target = (factor * s.faces as f64).round() as usize;
        assert!(
            s.remesh_faces <= target + 2 && s.remesh_faces + 2 >= target,
            "{}: {} faces for a target of {target}",
            s.name,
            s.remesh_faces
        );
        assert_eq!(s.stats.refinements > 0, factor > 1.0, "{}", s.name);
        assert!(s.ls3_faces >= target, "{}", s.name);
        counts.push(s.remesh_vertices);
    }
    assert!(
        m.shapes.iter().any(|s| s.stats.refinements > 0),
        "no pose above what LS3 Loop leaves: the refinement is untested"
    );
    counts.sort_unstable();
    counts.dedup();
    assert!(counts.len() >= 4, "poses of one size: {counts:?}");

    // One shape alone gets the same remesh.
    let alone = dir.path().join("alone");
    let o = build(
        &input,
        &alone,
        &[&args[..], &["--only", "^finger3$"]].concat(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let rel = Path::new("shapes/finger3.off");
    assert_eq!(
        std::fs::read(out.join(rel)).unwrap(),
        std::fs::read(alone.join(rel)).unwrap()
    );

    // π_ÂB̂ = from_orig_B ∘ to_orig_A (the originals share their vertices).
    let to_orig = read_map(&out.join("maps/finger1.to_orig.txt"));
    let from_orig = read_map(&out.join("maps/finger4.from_orig.txt"));
    let pair = read_map(&out.join("pairs/finger1/finger4.txt"));
    let composed: Vec<u32> = to_orig.iter().map(|&v| from_orig[v as usize]).collect();
    assert_eq!(pair, composed);
}

/// One column of `report/matching.csv` for (method, dataset, source, target).
fn matching_cell(out: &Path, key: [&str; 4], column: &str) -> String {
    let text = std::fs::read_to_string(out.join("report/matching.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let at = |c: &str| header.iter().position(|h| *h == c).unwrap();
    let row: Vec<&str> = lines
        .map(|l| l.split(',').collect::<Vec<_>>())
        .find(|r| {
            ["method", "dataset", "source", "target"]
                .iter()
                .zip(key)
                .all(|(c, v)| r[at(c)] == v)
        })
        .unwrap_or_else(|| panic!("no row {key:?} in {}", out.display()));
    row[at(column)].to_string()
}

/// σ = 0 is the plain build; σ > 0 moves every vertex along its clean normal by about σ
/// mean edge lengths, keeps triangles, correspondences and ground truth, and scores on
/// the clean remesh: a map scores the same AGE as on the plain build.
#[test]
fn noise_moves_vertices_along_normals_and_keeps_the_ground_truth_and_its_scores() {
    let dir = tempfile::tempdir().unwrap();
    let input = finger_input(dir.path());
    let plain = plain_with_zero_change(&input, dir.path(), "noise:sigma=0");
    let noisy = built(&input, &dir.path().join("noisy"), "noise:sigma=0.4,seed=2");
    assert_has_plain_files(&plain, &noisy);
    let m = Manifest::read(&noisy).unwrap();
    for s in &m.shapes {
        assert_eq!(s.data_path(), format!("data/{}.off", s.name));
        let clean = taco::io::read_mesh(&noisy.join(s.remesh_path())).unwrap();
        let data = taco::io::read_mesh(&noisy.join(s.data_path())).unwrap();
        assert_eq!(data.triangles, clean.triangles, "{}", s.name);
        let normals = clean.vertex_normals();
        let mut sum_sq = 0.0;
        for ((p, q), n) in clean.positions.iter().zip(&data.positions).zip(&normals) {
            let d = taco::mesh::sub(*q, *p);
            let along = taco::mesh::dot(d, *n);
            let across = taco::mesh::norm(taco::mesh::sub(d, n.map(|c| c * along)));
            assert!(
                across <= 1e-12 * (1.0 + along.abs()),
                "{}: {across}",
                s.name
            );
            sum_sq += along * along;
        }
        let rms = (sum_sq / clean.n_vertices() as f64).sqrt() / clean.mean_edge_length();
        assert!(
            (rms / 0.4 - 1.0).abs() < 0.1,
            "{}: σ = {rms} edge lengths",
            s.name
        );
    }

    // The ground truth scores AGE 0, and a wrong map the same AGE on both builds.
    let ext = dir.path().join("ext");
    let truth = std::fs::read_to_string(plain.join("pairs/finger0/finger1.txt")).unwrap();
    let truth: Vec<&str> = truth.lines().collect();
    let rolled: Vec<&str> = (0..truth.len())
        .map(|i| truth[(i + 37) % truth.len()])
        .collect();
    for (method, lines) in [("truth", &truth), ("rolled", &rolled)] {
        let p = ext.join(method).join("taco/finger0/finger1.txt");
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(&p, lines.join("\n") + "\n").unwrap();
    }
    for out in [&plain, &noisy] {
        let o = common::taco()
            .args(["-q", "bench"])
            .arg(out)
            .args(["--eval-sample", "0", "--only", "^finger[01]$"])
            .arg(format!("--external=truth={}", ext.join("truth").display()))
            .arg(format!(
                "--external=rolled={}",
                ext.join("rolled").display()
            ))
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let key = |method| [method, "taco", "finger0", "finger1"];
    assert_eq!(
        matching_cell(&noisy, key("truth"), "age")
            .parse::<f64>()
            .unwrap(),
        0.0
    );
    let age = matching_cell(&noisy, key("rolled"), "age");
    assert!(age.parse::<f64>().unwrap() > 0.01, "{age}");
    assert_eq!(age, matching_cell(&plain, key("rolled"), "age"));

    // eval: the geodesic distortion is the clean remesh's (the plain build's, to the bit);
    // the distances are the noisy data's to the original surface (farther than the plain
    // remesh's).
    let mut quality = Vec::new();
    for out in [&plain, &noisy] {
        let o = common::taco()
            .args(["-q", "eval"])
            .arg(out)
            .args([
                "--metrics",
                "distances,geodesic",
                "--geodesic-samples",
                "200",
            ])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
        let text = std::fs::read_to_string(out.join("report/quality.csv")).unwrap();
        let mut lines = text.lines();
        let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
        let rows: Vec<Vec<String>> = lines
            .map(|l| l.split(',').map(String::from).collect())
            .collect();
        quality.push((header, rows));
    }
    let column = |b: usize, c: &str| -> Vec<String> {
        let (header, rows) = &quality[b];
        let at = header.iter().position(|h| h == c).unwrap();
        rows.iter().map(|r| r[at].clone()).collect()
    };
    assert_eq!(
        column(0, "geodesic_distortion"),
        column(1, "geodesic_distortion")
    );
    for (clean, noisy) in column(0, "hausdorff").iter().zip(column(1, "hausdorff")) {
        let (clean, noisy): (f64, f64) = (clean.parse().unwrap(), noisy.parse().unwrap());
        assert!(
            noisy > clean,
            "Hausdorff {noisy} of the noisy data, {clean} of the remesh"
        );
    }

    // The paper's build into the same folder reuses nothing of the track's: its outputs
    // are the plain build's and data/ is gone.
    assert!(build(&input, &noisy, &[]).status.success());
    let outputs = |out: &Path| {
        let mut files = build_files(out);
        files.retain(|p, _| {
            ["shapes", "maps", "pairs", "vts", "data"]
                .iter()
                .any(|d| p.starts_with(d))
        });
        files
    };
    assert_eq!(outputs(&noisy), outputs(&plain));
    assert!(!noisy.join("data").exists());
}

/// Builds `input` into `dir/plain` without a track and into `dir/zero` with `track`, whose
/// change is set to nothing, asserts that both hold the same bytes, and returns the plain
/// build.
fn plain_with_zero_change(input: &Path, dir: &Path, track: &str) -> PathBuf {
    let (plain, zero) = (dir.join("plain"), dir.join("zero"));
    assert!(build(input, &plain, &[]).status.success());
    built(input, &zero, track);
    assert_eq!(build_files(&plain), build_files(&zero), "--track {track}");
    plain
}

/// Builds `input` into `out` with `--track track`, succeeding; returns `out`.
fn built(input: &Path, out: &Path, track: &str) -> PathBuf {
    let o = build(input, out, &["--track", track]);
    assert!(o.status.success(), "{track}: {}", stderr(&o));
    out.to_path_buf()
}

/// Every file of the plain build is in `out` with the same bytes (a track adds data).
fn assert_has_plain_files(plain: &Path, out: &Path) {
    let files = build_files(out);
    for (p, bytes) in &build_files(plain) {
        assert_eq!(
            files.get(p),
            Some(bytes),
            "{} differs from the plain build",
            p.display()
        );
    }
}

/// The pair files under `dir` (A/B, sorted).
fn pair_names(dir: &Path) -> Vec<String> {
    let mut names = Vec::new();
    for a in std::fs::read_dir(dir).unwrap().flatten() {
        for b in std::fs::read_dir(a.path()).unwrap().flatten() {
            let file = b.file_name().to_string_lossy().into_owned();
            if let Some(stem) = file.strip_suffix(".txt") {
                names.push(format!("{}/{stem}", a.file_name().to_string_lossy()));
            }
        }
    }
    names.sort();
    names
}

/// `taco match OUT MATCH… PAIRS…`, then `taco bench OUT BENCH… PAIRS…`, both succeeding.
fn match_and_bench(out: &Path, matching: &[&str], bench: &[&str], pairs: &[&str]) {
    for (command, options) in [("match", matching), ("bench", bench)] {
        let o = common::taco()
            .args(["-q", command])
            .arg(out)
            .args(options)
            .args(pairs)
            .output()
            .unwrap();
        assert!(o.status.success(), "{command} {options:?}: {}", stderr(&o));
    }
}

/// Writes `truth` as the map of `pair` of `dataset` under `ext` (an external method's
/// folder).
fn write_external(ext: &Path, dataset: &str, pair: &str, truth: &[u32]) {
    let p = ext.join(format!("{dataset}/{pair}.txt"));
    std::fs::create_dir_all(p.parent().unwrap()).unwrap();
    let lines: Vec<String> = truth.iter().map(u32::to_string).collect();
    std::fs::write(&p, lines.join("\n") + "\n").unwrap();
}

/// `taco bench OUT --eval-sample 300 SAMPLE… --external=truth=EXT`, succeeding.
fn bench_truth(out: &Path, sample: &[&str], ext: &Path) {
    let o = common::taco()
        .args(["-q", "bench"])
        .arg(out)
        .args(["--eval-sample", "300"])
        .args(sample)
        .arg(format!("--external=truth={}", ext.display()))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
}

/// `--pairs-sample` gives `taco match` and `taco bench` the same few pairs on the paper's
/// build and on a track's, and the report says which.
#[test]
fn a_pair_sample_is_the_same_on_every_build_of_a_dataset() {
    let dir = tempfile::tempdir().unwrap();
    let input = finger_input(dir.path());
    let mut matched = Vec::new();
    for (name, track) in [("plain", "paper"), ("noisy", "noise:sigma=0.2")] {
        let out = dir.path().join(name);
        assert!(build(&input, &out, &["--track", track]).status.success());
        let sample = ["--pairs-sample", "4", "--pairs-seed", "5"];
        match_and_bench(
            &out,
            &["--method", "fmaps"],
            &["--eval-sample", "0"],
            &sample,
        );
        let taco_maps = pair_names(&out.join("matches/fmaps/taco"));
        assert_eq!(taco_maps.len(), 4, "{taco_maps:?}");
        assert_eq!(taco_maps, pair_names(&out.join("matches/fmaps/tosca")));
        let summary = std::fs::read_to_string(out.join("report/summary.md")).unwrap();
        assert!(
            summary.contains("`--pairs-sample 4 --pairs-seed 5`"),
            "{summary}"
        );
        let scored = std::fs::read_to_string(out.join("report/matching.csv")).unwrap();
        assert_eq!(scored.lines().count(), 1 + 2 * 4, "{scored}");
        matched.push(taco_maps);
    }
    assert_eq!(matched[0], matched[1]);
    // The methods get the noisy data: FMaps' map of a pair differs from the plain build's.
    let map = |build: &str| {
        let first = &matched[0][0];
        std::fs::read(
            dir.path()
                .join(build)
                .join(format!("matches/fmaps/taco/{first}.txt")),
        )
        .unwrap()
    };
    assert_ne!(map("plain"), map("noisy"));
    // The tracks table: the noise build beside the plain one, on the same four pairs, with
    // the ground truth of each from its evaluation (the noisy one without geodesics).
    let plain = dir.path().join("plain");
    for (build, metrics) in [("plain", "distances,geodesic"), ("noisy", "distances")] {
        common::run_ok(
            common::taco()
                .args(["-q", "eval"])
                .arg(dir.path().join(build))
                .args(["--metrics", metrics, "--geodesic-samples", "200"]),
        );
    }
    // A track built and evaluated but not matched yet: its ground truth is shown, its
    // column is —, and a warning says how to score it.
    let strong = dir.path().join("strong");
    assert!(build(&input, &strong, &["--track", "strong"])
        .status
        .success());
    common::run_ok(
        common::taco()
            .args(["-q", "eval"])
            .arg(&strong)
            .args(["--metrics", "distances"]),
    );
    let o = common::run_ok(
        common::taco()
            .arg("report")
            .arg(&plain)
            .arg("--tracks")
            .arg(dir.path().join("noisy"))
            .arg(&strong),
    );
    assert!(
        stderr(&o).contains(&format!("--tracks {}: not scored", strong.display())),
        "{}",
        stderr(&o)
    );
    let csv = std::fs::read_to_string(plain.join("report/tracks.csv")).unwrap();
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows.len(), 2, "{csv}");
    let (paper, noise) = (&rows[0], &rows[1]);
    assert_eq!(paper[..4], ["fmaps", "paper", "4", "4"]);
    assert_eq!(noise[..4], ["fmaps", "noise", "4", "4"]);
    // The same pairs: TOSCA's and the paper build's means are the same on both rows, and
    // the paper row compares the paper build with itself.
    assert_eq!(paper[4..8], noise[4..8]);
    assert_eq!(paper[6..8], paper[8..10]);
    assert_ne!(noise[8], paper[8]);
    let summary = std::fs::read_to_string(plain.join("report/summary.md")).unwrap();
    assert!(
        summary.contains("| method | TOSCA | paper | noise | strong |"),
        "{summary}"
    );
    let fmaps = summary
        .lines()
        .skip_while(|l| !l.starts_with("| method | TOSCA | paper | noise | strong |"))
        .find(|l| l.starts_with("| fmaps | "))
        .unwrap();
    assert!(
        fmaps.ends_with(" | — |") && !fmaps.contains("| — | —"),
        "{fmaps}"
    );
    assert!(plain.join("report/tracks_curves.png").is_file());
    // Ground truth per track, from each build's quality.csv: the paper's Hausdorff and
    // distortion, the noisy mesh's Hausdorff (farther from the surface), no distortion.
    let quality = |build: &str, column: &str| -> Vec<f64> {
        let text =
            std::fs::read_to_string(dir.path().join(build).join("report/quality.csv")).unwrap();
        let mut lines = text.lines();
        let head: Vec<&str> = lines.next().unwrap().split(',').collect();
        let at = head.iter().position(|h| *h == column).unwrap();
        lines
            .map(|l| l.split(',').nth(at).unwrap().parse().unwrap())
            .collect()
    };
    let row = |track: &str| -> Vec<String> {
        let line = summary
            .lines()
            .find(|l| l.starts_with(&format!("| {track} | 5 | 0 | ×")))
            .unwrap_or_else(|| panic!("no ground-truth row for {track}:\n{summary}"));
        line.split('|').map(|c| c.trim().to_string()).collect()
    };
    let max = |v: Vec<f64>| v.into_iter().fold(f64::NEG_INFINITY, f64::max);
    let (paper, noise) = (row("paper"), row("noise"));
    assert!(summary.contains("| below 2.2 % / evaluated |"), "{summary}");
    let unscored = row("strong");
    assert!(unscored[5] != "—" && unscored[6] == "—", "{unscored:?}");
    // An unscored base build: the ground truth of both, no scores.
    common::run_ok(
        common::taco()
            .args(["-q", "report"])
            .arg(&strong)
            .arg("--tracks")
            .arg(dir.path().join("noisy")),
    );
    let own = std::fs::read_to_string(strong.join("report/summary.md")).unwrap();
    for track in ["strong", "noise"] {
        assert!(own.contains(&format!("| {track} | 5 | 0 | ×")), "{own}");
    }
    assert!(own.contains("| method | TOSCA | strong | noise |"), "{own}");
    // Its noise panel has no TOSCA curves to compare with, and says so.
    let svg = std::fs::read_to_string(strong.join("report/tracks_curves.svg")).unwrap();
    assert!(svg.contains("noise (dashed; TOSCA not scored)"), "{svg}");
    assert!(!svg.contains("TOSCA (solid)"), "{svg}");
    // Nothing scored at all (strong beside a copy of itself): no figure, none embedded.
    let copy = dir.path().join("strong_copy");
    assert!(std::process::Command::new("cp")
        .arg("-r")
        .arg(&strong)
        .arg(&copy)
        .status()
        .unwrap()
        .success());
    common::run_ok(
        common::taco()
            .args(["-q", "report"])
            .arg(&strong)
            .arg("--tracks")
            .arg(&copy),
    );
    let bare = std::fs::read_to_string(strong.join("report/summary.md")).unwrap();
    assert!(bare.contains("No build is scored yet"), "{bare}");
    assert!(!bare.contains("tracks_curves"), "{bare}");
    assert!(!strong.join("report/tracks_curves.svg").exists());
    assert!(!strong.join("report/tracks_curves.png").exists());
    let hausdorff_max = |cell: &str| -> f64 {
        cell.split('(')
            .nth(1)
            .unwrap()
            .trim_end_matches(')')
            .parse()
            .unwrap()
    };
    let paper_hausdorff = max(quality("plain", "hausdorff_rel_diag"));
    let noise_hausdorff = max(quality("noisy", "hausdorff_rel_diag"));
    assert!(
        (hausdorff_max(&paper[5]) / paper_hausdorff - 1.0).abs() < 0.01,
        "{paper:?}"
    );
    assert!(
        (hausdorff_max(&noise[5]) / noise_hausdorff - 1.0).abs() < 0.01,
        "{noise:?}"
    );
    assert!(noise_hausdorff > paper_hausdorff);
    // Noise moves vertices, not their count: the same size factors as the paper's.
    assert_eq!(paper[4], noise[4]);
    let distortion = max(quality("plain", "geodesic_distortion"));
    assert!(distortion > 0.0 && distortion < 0.022, "{distortion}");
    assert!(
        paper[6].ends_with(&format!("({:.3} %)", 100.0 * distortion)),
        "{paper:?}"
    );
    assert_eq!(
        (paper[7].as_str(), noise[6].as_str(), noise[7].as_str()),
        ("5/5", "—", "—")
    );
    let o = common::taco()
        .args(["report"])
        .arg(&plain)
        .arg("--tracks")
        .arg(dir.path())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("not a build folder"), "{}", stderr(&o));
}

/// MIXED pairs run from an original A to a remesh B̂: FMaps gets A's original and B's
/// remesh (its map has A's original vertex count and points into B̂), and `taco bench`
/// scores it against π_BB̂ on B̂ with the sample TACO's pairs use.
#[test]
fn mixed_pairs_match_an_original_to_a_remesh() {
    let dir = tempfile::tempdir().unwrap();
    let input = finger_input(dir.path());
    let out = dir.path().join("out");
    assert!(build(&input, &out, &[]).status.success());
    let sample = ["--pairs-sample", "3", "--pairs-seed", "1"];
    match_and_bench(
        &out,
        &["--method", "fmaps", "--dataset", "all"],
        &["--eval-sample", "300"],
        &sample,
    );
    let pairs = pair_names(&out.join("matches/fmaps/mixed"));
    assert_eq!(pairs, pair_names(&out.join("matches/fmaps/taco")));
    assert_eq!(pairs.len(), 3);
    let count = |off: &Path| -> usize {
        let mesh = taco::io::read_mesh(off).unwrap();
        mesh.n_vertices()
    };
    for pair in &pairs {
        let (a, b) = pair.split_once('/').unwrap();
        let map = read_map(&out.join(format!("matches/fmaps/mixed/{pair}.txt")));
        let (n_a, n_b) = (
            count(&input.join(format!("{a}.off"))),
            count(&out.join(format!("shapes/{b}.off"))),
        );
        assert_eq!(map.len(), n_a);
        assert!(map.iter().all(|&v| (v as usize) < n_b));
        // Neither TOSCA's nor TACO's problem.
        for d in ["tosca", "taco"] {
            let other = read_map(&out.join(format!("matches/fmaps/{d}/{pair}.txt")));
            assert_ne!(map, other, "{pair}: MIXED's map is {d}'s");
        }
        let key = |d| ["fmaps", d, a, b];
        let cell = |d, c| matching_cell(&out, key(d), c);
        assert_eq!(cell("mixed", "n_source"), n_a.to_string());
        assert_eq!(cell("mixed", "n_target"), cell("taco", "n_target"));
        // The same geodesic diameter of B̂: MIXED is scored on TACO's target.
        assert_eq!(cell("mixed", "diam"), cell("taco", "diam"));
        let age: f64 = cell("mixed", "age").parse().unwrap();
        assert!(age > 0.0 && age < 0.2, "{pair}: AGE {age}");
    }
    let summary = std::fs::read_to_string(out.join("report/summary.md")).unwrap();
    assert!(
        summary.contains("| MIXED | MIXED / TOSCA AGE |"),
        "{summary}"
    );
}

/// The `partial` track: keep=1 is the plain build; a part's vertices are its remesh's
/// (`data/NAME.to_remesh.txt`), its faces are remesh faces holding about `keep` of the
/// area, and PARTIAL pairs (part → full remesh) are matched and scored against π_ÂB̂
/// through the inclusion: the ground truth scores AGE 0, FMaps' map has the part's length.
#[test]
fn partial_parts_are_pieces_of_the_remesh_matched_to_the_full_remesh() {
    let dir = tempfile::tempdir().unwrap();
    let input = finger_input(dir.path());
    let plain = plain_with_zero_change(&input, dir.path(), "partial:keep=1");
    let out = built(&input, &dir.path().join("out"), "partial:keep=0.6,seed=3");
    assert_has_plain_files(&plain, &out);
    let m = Manifest::read(&out).unwrap();
    for s in &m.shapes {
        let remesh = taco::io::read_mesh(&out.join(s.remesh_path())).unwrap();
        let part = taco::io::read_mesh(&out.join(format!("data/{}.off", s.name))).unwrap();
        let to_remesh = read_map(&out.join(format!("data/{}.to_remesh.txt", s.name)));
        assert_eq!(s.data_vertices, Some(part.n_vertices()));
        assert_eq!(to_remesh.len(), part.n_vertices());
        assert!(to_remesh.windows(2).all(|w| w[0] < w[1]), "increasing");
        for (p, &v) in part.positions.iter().zip(&to_remesh) {
            assert_eq!(*p, remesh.positions[v as usize], "{}", s.name);
        }
        let faces: std::collections::BTreeSet<[u32; 3]> =
            remesh.triangles.iter().copied().collect();
        for t in &part.triangles {
            assert!(
                faces.contains(&t.map(|v| to_remesh[v as usize])),
                "{}",
                s.name
            );
        }
        let share = part.area() / remesh.area();
        assert!(
            (0.5..0.65).contains(&share),
            "{}: area share {share}",
            s.name
        );
    }

    let sample = ["--pairs-sample", "3", "--pairs-seed", "1"];
    match_and_bench(
        &out,
        &["--method", "fmaps", "--dataset", "all"],
        &["--eval-sample", "300"],
        &sample,
    );
    let pairs = pair_names(&out.join("matches/fmaps/partial"));
    assert_eq!(pairs, pair_names(&out.join("matches/fmaps/taco")));
    // The ground truth as a map: π_ÂB̂ through the inclusion.
    let ext = dir.path().join("ext");
    for pair in &pairs {
        let (a, b) = pair.split_once('/').unwrap();
        let full = read_map(&out.join(format!("pairs/{pair}.txt")));
        let to_remesh = read_map(&out.join(format!("data/{a}.to_remesh.txt")));
        let truth: Vec<u32> = to_remesh.iter().map(|&v| full[v as usize]).collect();
        write_external(&ext, "partial", pair, &truth);
        let map = read_map(&out.join(format!("matches/fmaps/partial/{pair}.txt")));
        assert_eq!(map.len(), to_remesh.len());
        let n_b = taco::io::read_mesh(&out.join(format!("shapes/{b}.off")))
            .unwrap()
            .n_vertices();
        assert!(map.iter().all(|&v| (v as usize) < n_b));
        let record: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(out.join(format!("matches/fmaps/partial/{pair}.json")))
                .unwrap(),
        )
        .unwrap();
        let sources = record["value"]["landmarks"]["source"].as_array().unwrap();
        assert!(!sources.is_empty());
        assert!(sources
            .iter()
            .all(|l| (l.as_u64().unwrap() as usize) < to_remesh.len()));
    }
    bench_truth(&out, &sample, &ext);
    for pair in &pairs {
        let (a, b) = pair.split_once('/').unwrap();
        let cell = |method, c| matching_cell(&out, [method, "partial", a, b], c);
        assert_eq!(cell("truth", "age").parse::<f64>().unwrap(), 0.0, "{pair}");
        let age: f64 = cell("fmaps", "age").parse().unwrap();
        assert!(age > 0.0 && age < 0.3, "{pair}: AGE {age}");
        assert_eq!(
            cell("fmaps", "diam"),
            matching_cell(&out, ["fmaps", "taco", a, b], "diam")
        );
    }
    let summary = std::fs::read_to_string(out.join("report/summary.md")).unwrap();
    assert!(
        summary.contains("| PARTIAL | PARTIAL / TOSCA AGE |"),
        "{summary}"
    );
}

/// The `pointcloud` track: points on the remesh's surface at their own density (no two
/// closer than the Poisson-disk radius), with exact nearest-vertex maps both ways; POINTS
/// pairs run FMaps and ZoomOut on the point-cloud Laplacian, and are scored on B̂ through
/// the nearest remesh vertices: the ground truth scores AGE 0.
#[test]
fn pointcloud_samples_the_surface_and_matches_clouds_through_their_laplacian() {
    let dir = tempfile::tempdir().unwrap();
    let input = finger_input(dir.path());
    let out = dir.path().join("out");
    let o = build(&input, &out, &["--track", "pointcloud:density=0.5,seed=4"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let track = &manifest_sans_timings(&out)["track"];
    assert_eq!(track["name"], "pointcloud", "{track}");
    let m = Manifest::read(&out).unwrap();
    let nearest = |from: &[[f64; 3]], to: &[[f64; 3]]| -> Vec<u32> {
        from.iter()
            .map(|p| {
                (0..to.len())
                    .min_by(|&i, &j| {
                        let (a, b) = (taco::mesh::dist(*p, to[i]), taco::mesh::dist(*p, to[j]));
                        a.total_cmp(&b).then(i.cmp(&j))
                    })
                    .unwrap() as u32
            })
            .collect()
    };
    for s in &m.shapes {
        let remesh = taco::io::read_mesh(&out.join(s.remesh_path())).unwrap();
        let cloud = taco::io::read_points(&out.join(format!("data/{}.off", s.name))).unwrap();
        assert_eq!(cloud.n_faces(), 0);
        assert_eq!(s.data_vertices, Some(cloud.n_vertices()));
        let share = cloud.n_vertices() as f64 / remesh.n_vertices() as f64;
        assert!(
            (0.3..0.7).contains(&share),
            "{}: {share} points per vertex",
            s.name
        );
        let r = 0.75 * (remesh.area() / (0.5 * remesh.n_vertices() as f64).round()).sqrt();
        let p = &cloud.positions;
        for i in 0..p.len() {
            for j in i + 1..p.len() {
                assert!(taco::mesh::dist(p[i], p[j]) >= r, "{}: {i}, {j}", s.name);
            }
        }
        let to_remesh = read_map(&out.join(format!("data/{}.to_remesh.txt", s.name)));
        let from_remesh = read_map(&out.join(format!("data/{}.from_remesh.txt", s.name)));
        assert_eq!(to_remesh, nearest(p, &remesh.positions), "{}", s.name);
        assert_eq!(from_remesh, nearest(&remesh.positions, p), "{}", s.name);
    }

    let sample = ["--pairs-sample", "2", "--pairs-seed", "1"];
    match_and_bench(
        &out,
        &["--method", "zoomout", "--dataset", "all"],
        &["--eval-sample", "300"],
        &sample,
    );
    let pairs = pair_names(&out.join("matches/zoomout/points"));
    assert_eq!(pairs, pair_names(&out.join("matches/fmaps/taco")));
    let ext = dir.path().join("ext");
    for pair in &pairs {
        let (a, b) = pair.split_once('/').unwrap();
        let full = read_map(&out.join(format!("pairs/{pair}.txt")));
        let to_remesh = read_map(&out.join(format!("data/{a}.to_remesh.txt")));
        let from_remesh = read_map(&out.join(format!("data/{b}.from_remesh.txt")));
        let truth: Vec<u32> = to_remesh
            .iter()
            .map(|&v| from_remesh[full[v as usize] as usize])
            .collect();
        write_external(&ext, "points", pair, &truth);
        // Into B's cloud, which has fewer points than B's remesh has vertices.
        let cloud_b = read_map(&out.join(format!("data/{b}.to_remesh.txt"))).len();
        assert!(cloud_b < from_remesh.len(), "{b}: {cloud_b} points");
        for method in ["fmaps", "zoomout"] {
            let map = read_map(&out.join(format!("matches/{method}/points/{pair}.txt")));
            assert_eq!(map.len(), to_remesh.len());
            assert!(
                map.iter().all(|&v| (v as usize) < cloud_b),
                "{method} {pair}"
            );
        }
    }
    bench_truth(&out, &sample, &ext);
    for pair in &pairs {
        let (a, b) = pair.split_once('/').unwrap();
        let cell = |method, c| matching_cell(&out, [method, "points", a, b], c);
        assert_eq!(cell("truth", "age").parse::<f64>().unwrap(), 0.0, "{pair}");
        for method in ["fmaps", "zoomout"] {
            let age: f64 = cell(method, "age").parse().unwrap();
            assert!(age > 0.0 && age < 0.2, "{method} {pair}: AGE {age}");
        }
        assert_eq!(
            cell("fmaps", "diam"),
            matching_cell(&out, ["fmaps", "taco", a, b], "diam")
        );
    }
    // Scalable FMaps and ReMatching need faces: POINTS is refused by name, per pair.
    let o = common::taco()
        .args(["-q", "match"])
        .arg(&out)
        .args(["--method", "scalable", "--dataset", "points"])
        .args(sample)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("a point cloud, without faces"),
        "{}",
        stderr(&o)
    );
}
