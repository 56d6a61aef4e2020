//! Headless Chromium for the browser tests (replay pages, the dashboard).

use std::path::{Path, PathBuf};
use std::process::Command;

use super::Scratch;

/// The browser: `MFPRC_CHROMIUM`, else `chromium` or `chromium-browser` on the PATH.
pub fn chromium() -> PathBuf {
    if let Some(p) = std::env::var_os("MFPRC_CHROMIUM") {
        return PathBuf::from(p);
    }
    for name in ["chromium", "chromium-browser", "google-chrome"] {
        if let Ok(out) = Command::new("sh")
            .arg("-c")
            .arg(format!("command -v {name}"))
            .output()
            && out.status.success()
        {
            return PathBuf::from(String::from_utf8_lossy(&out.stdout).trim());
        }
    }
    panic!(
        "no Chromium: the browser tests need it (`apt-get install chromium`, or run `bash tests/run.sh`, which installs it)"
    );
}

/// Runs headless Chromium on `url` for `budget_ms` of virtual time with extra `args`;
/// returns (stdout, stderr).
pub fn browse(scratch: &Scratch, url: &str, budget_ms: u32, args: &[&str]) -> (String, String) {
    let profile = scratch.path("chromium-profile");
    let out = Command::new(chromium())
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu-sandbox",
            "--use-angle=swiftshader",
            "--enable-unsafe-swiftshader",
            "--no-first-run",
            "--disable-extensions",
            "--enable-logging=stderr",
            "--v=0",
            "--window-size=1000,700",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg(format!("--virtual-time-budget={budget_ms}"))
        .args(args)
        .arg(url)
        .output()
        .expect("chromium runs");
    (
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Console messages Chromium logged (`CONSOLE(...)` lines) that are errors.
pub fn console_errors(stderr: &str) -> Vec<&str> {
    stderr
        .lines()
        .filter(|l| l.contains("CONSOLE") && (l.contains("Error") || l.contains("Uncaught")))
        .collect()
}

pub fn file_url(path: &Path, hash: &str) -> String {
    format!("file://{}#{hash}", path.canonicalize().unwrap().display())
}

/// Distinct colours of a PNG (RGB), counted up to 10 000.
pub fn distinct_colours(path: &Path) -> usize {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let channels = info.color_type.samples();
    let mut seen = std::collections::HashSet::new();
    for px in buf[..info.buffer_size()].chunks(channels) {
        seen.insert((px[0], px[1 % channels], px[2 % channels]));
        if seen.len() >= 10_000 {
            break;
        }
    }
    seen.len()
}
