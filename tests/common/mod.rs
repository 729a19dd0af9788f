//! Helpers shared by the end-to-end tests.

use std::path::Path;

/// The DOM of a page (a `file://` address, with a `#` part if wanted) as headless Chromium
/// leaves it once its scripts have run (a virtual time budget of 5 s: loads and timers of the
/// page, not the wall clock).
#[allow(dead_code)] // not every test file that includes this module uses it
pub fn headless_dom(address: &str) -> String {
    let browser = garmentgen::bench_browse::find_chromium()
        .expect("headless Chromium is needed (Debian: apt install chromium; .ci/run installs it)");
    // Chromium now and then prints no DOM at all when it starts under load (seen once in a full
    // suite run: an empty output, the same page fine on its own): up to three tries, each with
    // a profile of its own, and what it said on stderr if none gives a DOM
    let mut said = String::new();
    for _ in 0..3 {
        let profile = tempfile::tempdir().unwrap();
        let out =
            garmentgen::bench_browse::headless_chromium(browser, address, profile.path(), 5000)
                .unwrap();
        let dom = String::from_utf8_lossy(&out.stdout).into_owned();
        if dom.contains("<html") {
            return dom;
        }
        said = format!(
            "{}; stderr: {}",
            out.status,
            String::from_utf8_lossy(&out.stderr)
        );
    }
    panic!("{browser} gave no DOM for {address} in three tries ({said})")
}

#[allow(unused_imports)] // not every test file that includes this module uses it
pub use garmentgen::bench_browse::dom_attr;

/// Loads a page in headless Chromium and reads what its script recorded: how many images
/// decoded, of how many.
#[allow(dead_code)] // not every test file that includes this module uses it
pub fn headless_images_loaded(page: &Path) -> (usize, usize) {
    let dom = headless_dom(&format!("file://{}", page.display()));
    let attr = |name: &str| -> usize {
        dom_attr(&dom, name)
            .unwrap_or_else(|| panic!("no {name} in the page: {dom}"))
            .parse()
            .unwrap()
    };
    (attr("data-images-loaded"), attr("data-images"))
}

/// Every file under a dataset root but those under the given top-level folders (the ledgers,
/// with their timings; the Slurm scripts and logs): relative path -> bytes.
#[allow(dead_code)] // not every test file that includes this module uses it
pub fn dataset_files(root: &Path, skip: &[&str]) -> std::collections::BTreeMap<String, Vec<u8>> {
    let mut out = std::collections::BTreeMap::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            let rel = p.strip_prefix(root).unwrap().to_string_lossy().to_string();
            if skip.iter().any(|s| rel.starts_with(s)) {
                continue;
            }
            if p.is_dir() {
                stack.push(p);
            } else {
                out.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    out
}
