//! How long the 3-D report takes to show a pair in headless chromium, from the pick to the
//! drawn frame (the page's own `tacoDrawMs`: loading the data scripts, inflating, decoding,
//! colouring, uploading, drawing), each time in a fresh tab so nothing is cached:
//!
//! `TACO_REPORT=OUT/report/index.html TACO_PICK='class=michael&pair=michael0/michael1&dataset=taco&method=ground%20truth' cargo bench --bench viewer_load`
//!
//! Without `TACO_REPORT` it says so and measures nothing.

use std::time::Duration;

use headless_chrome::{Browser, LaunchOptions};

const RUNS: usize = 5;

fn main() {
    let Ok(page) = std::env::var("TACO_REPORT") else {
        eprintln!("viewer_load: set TACO_REPORT=OUT/report/index.html (and TACO_PICK) to measure");
        return;
    };
    let pick = std::env::var("TACO_PICK").unwrap_or_default();
    let page = std::fs::canonicalize(&page).expect("TACO_REPORT exists");
    let browser = Browser::new(LaunchOptions {
        path: Some("/usr/bin/chromium".into()),
        sandbox: false,
        window_size: Some((1200, 1000)),
        args: vec![
            "--enable-unsafe-swiftshader".as_ref(),
            "--use-angle=swiftshader".as_ref(),
        ],
        idle_browser_timeout: Duration::from_secs(300),
        ..LaunchOptions::default()
    })
    .expect("chromium starts");
    let mut times = Vec::new();
    for _ in 0..RUNS {
        let tab = browser.new_tab().expect("a tab");
        tab.navigate_to(&format!("file://{}#{pick}", page.display()))
            .expect("the page opens");
        tab.wait_for_element_with_custom_timeout(
            "body[data-state=drawn]",
            Duration::from_secs(120),
        )
        .expect("the pair is drawn");
        let ms = tab
            .evaluate("window.tacoDrawMs", false)
            .expect("evaluates")
            .value
            .and_then(|v| v.as_f64())
            .expect("a time");
        let status = tab
            .evaluate("document.getElementById('status').textContent", false)
            .expect("evaluates")
            .value;
        println!("{status:?}");
        times.push(ms);
        tab.close(true).ok();
    }
    times.sort_by(f64::total_cmp);
    println!(
        "viewer_load: {pick}: median {:.0} ms from pick to drawn (min {:.0}, max {:.0}, {RUNS} fresh tabs)",
        times[RUNS / 2],
        times[0],
        times[RUNS - 1]
    );
}
