//! The examples the README names are there: each `--example NAME` it mentions has its
//! `examples/NAME.rs`, whose header says how to run it (`cargo test` compiles them all).
//! Session 11 deleted the three with an unrelated change and the README kept naming them
//! until session 24; this test would have failed.

use std::path::Path;

#[test]
fn every_example_the_readme_names_exists() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let names: Vec<&str> = readme
        .split("--example ")
        .skip(1)
        .map(|rest| {
            let end = rest
                .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
                .unwrap_or(rest.len());
            &rest[..end]
        })
        .collect();
    assert!(names.len() >= 3, "the README names {names:?}");
    for name in names {
        let path = root.join("examples").join(format!("{name}.rs"));
        let text = std::fs::read_to_string(&path)
            .unwrap_or_else(|e| panic!("README names --example {name}: {}: {e}", path.display()));
        let how = format!("cargo run --release --example {name}");
        assert!(
            text.contains(&how),
            "{} does not say `{how}`",
            path.display()
        );
    }
}
