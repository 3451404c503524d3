//! The 3-D report in a real browser: Debian's chromium, headless, driven over the DevTools
//! protocol (`headless_chrome`), opens `report/index.html` from `file://`, draws a pair
//! with no console error, and the pattern transfer of the ground truth looks different
//! from that of a map that swaps the wolf's left and right. Skipped (with a reason) only
//! when chromium is missing outside `CI=true`.

mod common;

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use headless_chrome::browser::tab::Tab;
use headless_chrome::protocol::cdp::types::Event;
use headless_chrome::protocol::cdp::Page::CaptureScreenshotFormatOption;
use headless_chrome::{Browser, LaunchOptions};
use taco::io::read_mesh;

const CHROMIUM: &str = "/usr/bin/chromium";

fn chromium() -> Option<PathBuf> {
    let p = PathBuf::from(CHROMIUM);
    if p.is_file() {
        return Some(p);
    }
    assert!(
        !common::in_ci(),
        "{CHROMIUM} is missing: .ci/test-deps installs chromium"
    );
    common::skipped(&format!("{CHROMIUM} not found (apt install chromium)"));
    None
}

/// Per vertex of the TOSCA wolf0, the vertex nearest to its mirror image across x = mid:
/// the map wolf0 → wolf1 that swaps left and right (wolf1 shares wolf0's triangulation).
fn swapped_map(wolf0: &Path) -> String {
    let a = read_mesh(wolf0).unwrap();
    let bbox = a.bbox();
    let mid = 0.5 * (bbox.min[0] + bbox.max[0]);
    common::mirrored(&a, mid)
        .iter()
        .map(|v| format!("{v}\n"))
        .collect()
}

/// Waits until the page has drawn the current pick (or says why it cannot).
fn wait_drawn(tab: &Tab) {
    let state = tab
        .wait_for_element_with_custom_timeout("body[data-state=drawn]", Duration::from_secs(60))
        .map(|_| ());
    if state.is_err() {
        let status = tab
            .evaluate("document.body.dataset.state + ': ' + document.getElementById('status').textContent", false)
            .ok()
            .and_then(|r| r.value);
        panic!("the page did not draw: {status:?}");
    }
}

/// The text of the page's element `id`.
fn text_of(tab: &Tab, id: &str) -> Option<serde_json::Value> {
    tab.evaluate(
        &format!("document.getElementById('{id}').textContent"),
        false,
    )
    .unwrap()
    .value
}

/// Picks `method` in the viewer and returns the PNG of A's canvas once drawn.
fn pick(tab: &Tab, method: &str) -> Vec<u8> {
    let picked = tab
        .evaluate(
            &format!(
                "(() => {{ const m = document.getElementById('method'); m.value = '{method}'; \
             m.dispatchEvent(new Event('change')); return m.value; }})()"
            ),
            false,
        )
        .unwrap()
        .value;
    assert_eq!(
        picked,
        Some(serde_json::json!(method)),
        "the viewer offers {method}"
    );
    wait_drawn(tab);
    // Two animation frames: the compositor has the drawn canvas.
    tab.evaluate(
        "new Promise(r => requestAnimationFrame(() => requestAnimationFrame(() => r(true))))",
        true,
    )
    .unwrap();
    tab.find_element("#canvas-a")
        .unwrap()
        .capture_screenshot(CaptureScreenshotFormatOption::Png)
        .unwrap()
}

fn pixels(png_bytes: &[u8]) -> Vec<[u8; 3]> {
    let mut reader = png::Decoder::new(std::io::Cursor::new(png_bytes))
        .read_info()
        .unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let frame = reader.next_frame(&mut buf).unwrap();
    let step = frame.color_type.samples();
    buf[..frame.buffer_size()]
        .chunks_exact(step)
        .map(|p| [p[0], p[1], p[2]])
        .collect()
}

#[test]
fn the_report_opens_from_file_and_tells_the_ground_truth_from_a_swapped_map() {
    let Some(chromium) = chromium() else { return };
    let dir = tempfile::tempdir().unwrap();
    let Some(input) = common::linked_tosca(dir.path(), &["wolf"]) else {
        return;
    };
    let out = dir.path().join("out");
    let o = common::build(&input, &out, &[]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let ext = dir.path().join("swapped");
    std::fs::create_dir_all(ext.join("tosca/wolf0")).unwrap();
    std::fs::write(
        ext.join("tosca/wolf0/wolf1.txt"),
        swapped_map(&input.join("wolf0.off.gz")),
    )
    .unwrap();
    // A MIXED map (original wolf0 → remesh of wolf1): π_BB̂ itself.
    std::fs::create_dir_all(ext.join("mixed/wolf0")).unwrap();
    std::fs::copy(
        out.join("maps/wolf1.from_orig.txt"),
        ext.join("mixed/wolf0/wolf1.txt"),
    )
    .unwrap();
    // A file of an earlier report that the new one does not name goes.
    let stale = out.join("report/viewer/mesh/tosca/stale.js");
    std::fs::create_dir_all(stale.parent().unwrap()).unwrap();
    std::fs::write(&stale, "taco.data(\"mesh/tosca/stale\", \"\");\n").unwrap();
    common::run_ok(
        common::taco()
            .args(["-q", "bench", "--eval-sample", "300", "--external"])
            .arg(format!("swapped={}", ext.display()))
            .arg(&out),
    );
    let page = out.join("report/index.html");
    assert!(page.is_file());
    assert!(!stale.exists());

    let browser = Browser::new(LaunchOptions {
        path: Some(chromium),
        sandbox: false,
        window_size: Some((1200, 1000)),
        args: vec![
            "--enable-unsafe-swiftshader".as_ref(),
            "--use-angle=swiftshader".as_ref(),
        ],
        idle_browser_timeout: Duration::from_secs(120),
        ..LaunchOptions::default()
    })
    .unwrap();
    let tab = browser.new_tab().unwrap();
    let errors = Arc::new(Mutex::new(Vec::<String>::new()));
    let sink = Arc::clone(&errors);
    tab.enable_runtime().unwrap();
    tab.enable_log().unwrap();
    tab.add_event_listener(Arc::new(move |event: &Event| {
        let text = match event {
            Event::RuntimeExceptionThrown(e) => Some(format!("{:?}", e.params.exception_details)),
            Event::RuntimeConsoleAPICalled(e) if format!("{:?}", e.params.Type) == "Error" => {
                Some(format!("{:?}", e.params.args))
            }
            Event::LogEntryAdded(e) if format!("{:?}", e.params.entry.level) == "Error" => {
                Some(e.params.entry.text.clone())
            }
            _ => None,
        };
        if let Some(t) = text {
            sink.lock().unwrap().push(t);
        }
    }))
    .unwrap();
    tab.navigate_to(&format!("file://{}", page.display()))
        .unwrap();
    wait_drawn(&tab);

    let truth = pixels(&pick(&tab, "ground truth"));
    let swapped = pixels(&pick(&tab, "swapped"));
    let white = |p: &[u8; 3]| p.iter().all(|&c| c > 245);
    let drawn = truth.iter().filter(|p| !white(p)).count();
    assert!(
        drawn as f64 > 0.03 * truth.len() as f64,
        "the canvas is blank ({drawn} of {} pixels)",
        truth.len()
    );
    assert_eq!(truth.len(), swapped.len());
    let differ = truth
        .iter()
        .zip(&swapped)
        .filter(|(p, q)| p.iter().zip(q.iter()).any(|(a, b)| a.abs_diff(*b) > 24))
        .count();
    println!("canvas A: {drawn} pixels drawn, {differ} differ between the ground truth and the swapped map");
    assert!(
        differ as f64 > 0.2 * drawn as f64,
        "{differ} of {drawn} pixels differ"
    );
    // TACO has no swapped map: A's panel says so, B is still drawn.
    let state = tab
        .evaluate(
            "(() => { const d = document.getElementById('dataset'); d.value = 'taco'; \
             d.dispatchEvent(new Event('change')); return d.value; })()",
            false,
        )
        .unwrap()
        .value;
    assert_eq!(state, Some(serde_json::json!("taco")));
    tab.wait_for_element_with_custom_timeout("body[data-state=missing]", Duration::from_secs(60))
        .unwrap();
    let why = text_of(&tab, "missing-a");
    assert!(
        format!("{why:?}").contains("taco/wolf0/wolf1.txt"),
        "{why:?}"
    );
    // MIXED draws the original wolf0 beside the remesh of wolf1.
    tab.evaluate(
        "(() => { const d = document.getElementById('dataset'); d.value = 'mixed'; \
         d.dispatchEvent(new Event('change')); })()",
        false,
    )
    .unwrap();
    wait_drawn(&tab);
    let status = text_of(&tab, "status");
    assert!(format!("{status:?}").contains("mixed wolf0"), "{status:?}");
    let ms = tab.evaluate("window.tacoDrawMs", false).unwrap().value;
    println!("last pick drawn in {ms:?} ms");
    assert!(
        errors.lock().unwrap().is_empty(),
        "console errors: {:?}",
        errors.lock().unwrap()
    );
    // TOSCA's wolves share their triangles: one faces file, named by the first, none for
    // TACO's remeshes (each has its own).
    let viewer = out.join("report/viewer");
    assert!(viewer.join("faces/tosca/wolf0.js").is_file());
    assert!(!viewer.join("faces/taco").exists());
    // A mesh that fails to load is not remembered as failed: once its file is back,
    // picking the pair again draws it.
    let wolf2 = out.join("report/viewer/mesh/tosca/wolf2.js");
    let away = wolf2.with_extension("away");
    std::fs::rename(&wolf2, &away).unwrap();
    let pick_pair = "(() => { const d = document.getElementById('dataset'); d.value = 'tosca'; \
         d.dispatchEvent(new Event('change')); const p = document.getElementById('pair'); \
         p.value = 'wolf0/wolf2'; p.dispatchEvent(new Event('change')); \
         const m = document.getElementById('method'); m.value = 'ground truth'; \
         m.dispatchEvent(new Event('change')); return p.value; })()";
    let picked = tab.evaluate(pick_pair, false).unwrap().value;
    let offered = tab
        .evaluate(
            "[...document.getElementById('pair').options].map(o => o.value).join(' ')",
            false,
        )
        .unwrap()
        .value;
    assert_eq!(
        picked,
        Some(serde_json::json!("wolf0/wolf2")),
        "{offered:?}"
    );
    tab.wait_for_element_with_custom_timeout("body[data-state=missing]", Duration::from_secs(60))
        .unwrap();
    let why = text_of(&tab, "missing-b");
    assert!(format!("{why:?}").contains("wolf2"), "{why:?}");
    // A is drawn without B (grey: its transfer colours would be B's, as its panel says).
    let status = text_of(&tab, "status");
    assert!(format!("{status:?}").contains("B is missing"), "{status:?}");
    let why_a = text_of(&tab, "missing-a");
    assert_eq!(
        why_a,
        Some(serde_json::json!(
            "missing: the transfer's colours are B's, and B is missing"
        ))
    );
    std::fs::rename(&away, &wolf2).unwrap();
    tab.evaluate(pick_pair, false).unwrap();
    wait_drawn(&tab);
    let status = text_of(&tab, "status");
    assert!(format!("{status:?}").contains("→ wolf2"), "{status:?}");
    // The only console error: the file that was away.
    let errors = errors.lock().unwrap();
    assert_eq!(
        errors.as_slice(),
        ["Failed to load resource: net::ERR_FILE_NOT_FOUND"],
        "console errors"
    );
}
