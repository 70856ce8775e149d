//! `docs/reproduction.md` is what `synth reproduce` renders now.

use arcsynth_tests::root;

#[test]
fn reproduction_doc_is_fresh() {
    let fresh = synth::reproduction::render(&root()).unwrap();
    let path = root().join("docs/reproduction.md");
    let checked_in = std::fs::read_to_string(&path).unwrap_or_default();
    if checked_in != fresh {
        let line = checked_in
            .lines()
            .zip(fresh.lines())
            .position(|(a, b)| a != b)
            .map_or(String::from("(length differs)"), |k| {
                format!("first difference at line {}", k + 1)
            });
        panic!(
            "{} is stale, {line}; regenerate with `scripts/regenerate` and review the diff",
            path.display()
        );
    }
}
