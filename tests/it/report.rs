//! `pevsize report`: the page is self-contained (no script, no fetch), and
//! headless Chromium renders it — the DOM holds the front table and the SVG,
//! and its screenshot is not blank. Skipped, saying why, only where no
//! Chromium is installed — unless `PEVSIZE_BROWSER_TESTS=required`, which
//! `.ci/run` sets once Chromium is there (it installs the Debian package).

use std::path::Path;
use std::process::Command;

use crate::common::{read, run_ok};
use crate::plots::small_sweep;

/// The Chromium binary, if one is installed.
fn chromium() -> Option<&'static str> {
    ["chromium", "chromium-browser"].into_iter().find(|name| {
        Command::new(name)
            .arg("--version")
            .output()
            .is_ok_and(|o| o.status.success())
    })
}

/// Runs headless Chromium (at most 120 s, in a fresh profile) on `page`
/// with `args`; returns its stdout.
fn headless(browser: &str, page: &Path, args: &[&str]) -> String {
    let profile = tempfile::tempdir().unwrap();
    let out = Command::new("timeout")
        .arg("120")
        .arg(browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--no-first-run",
            "--hide-scrollbars",
        ])
        .arg(format!("--user-data-dir={}", profile.path().display()))
        .args(args)
        .arg(format!("file://{}", page.display()))
        .output()
        .expect("chromium runs");
    assert!(
        out.status.success(),
        "chromium {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Variance of the luminance (0–255) of an RGB(A) PNG, and its pixel count.
fn luminance_variance(png_path: &Path) -> (f64, usize) {
    let decoder = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(png_path).unwrap(),
    ));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    let channels = info.color_type.samples();
    assert!(channels >= 3, "{:?}", info.color_type);
    let lum: Vec<f64> = buf[..info.buffer_size()]
        .chunks(channels)
        .map(|p| 0.299 * f64::from(p[0]) + 0.587 * f64::from(p[1]) + 0.114 * f64::from(p[2]))
        .collect();
    let mean = lum.iter().sum::<f64>() / lum.len() as f64;
    let var = lum.iter().map(|l| (l - mean).powi(2)).sum::<f64>() / lum.len() as f64;
    (var, lum.len())
}

#[test]
fn the_report_is_one_self_contained_page() {
    let tmp = tempfile::tempdir().unwrap();
    let out = small_sweep(tmp.path());
    let line = run_ok(tmp.path(), &["report", "out"]);
    assert!(line.contains("out/report.html"), "{line}");
    let html = read(out.join("report.html"));
    for forbidden in ["<script", "src=", "href=", "@import", "url("] {
        assert!(!html.contains(forbidden), "the page has `{forbidden}`");
    }
    let front_rows = read(out.join("front.csv")).lines().count() - 1;
    assert_eq!(
        html.matches("<tr><td class=\"n\">").count(),
        front_rows,
        "one table row per front design"
    );
    for section in [
        "id=\"counts\"",
        "id=\"grid\"",
        "id=\"edges\"",
        "id=\"failures\"",
        "<svg",
    ] {
        assert!(html.contains(section), "no {section}");
    }
    assert!(
        html.contains("Reproduce with <code>pevsize sweep ")
            && html.contains("small.toml -o out --all"),
        "the command that wrote the folder"
    );
}

#[test]
fn chromium_renders_the_report_with_its_table_and_plot() {
    let Some(browser) = chromium() else {
        assert!(
            std::env::var("PEVSIZE_BROWSER_TESTS").as_deref() != Ok("required"),
            "PEVSIZE_BROWSER_TESTS=required, but no chromium is installed"
        );
        println!("skipped: no chromium installed (Debian package `chromium`; .ci/run installs it)");
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let out = small_sweep(tmp.path());
    run_ok(tmp.path(), &["report", "out", "-o", "report.html"]);
    let page = tmp.path().join("report.html");
    let dom = headless(browser, &page, &["--dump-dom"]);
    assert!(dom.contains("<table class=\"front\">"), "{dom}");
    assert!(dom.contains("<svg") && dom.contains("front-point"), "{dom}");
    let front_rows = read(out.join("front.csv")).lines().count() - 1;
    assert_eq!(dom.matches("class=\"front-point\"").count(), front_rows);
    let shot = tmp.path().join("shot.png");
    headless(
        browser,
        &page,
        &[
            &format!("--screenshot={}", shot.display()),
            "--window-size=1100,1600",
        ],
    );
    let (variance, pixels) = luminance_variance(&shot);
    assert_eq!(pixels, 1100 * 1600, "the window size");
    assert!(
        variance > 100.0,
        "the screenshot is blank: variance {variance}"
    );
}
