//! Fuzz-style property tests: the spec loader never panics, whatever the text. Arbitrary
//! strings, arbitrary TOML-looking token soup, and mutations of the paper's spec (numbers
//! replaced by extreme values, lines deleted or duplicated, bytes spliced) all come back as
//! `Ok` or as a `InputError` that renders.

use std::path::Path;

use proptest::prelude::*;
use synth::spec::Spec;

fn base() -> String {
    // A coarse fidelity grid keeps each load cheap; mutations may still change it.
    std::fs::read_to_string(arcsynth_tests::spec("paper_line.toml"))
        .unwrap()
        .replacen("fidelity_grid = 41", "fidelity_grid = 5", 1)
}

fn load(text: String) {
    match Spec::parse(Path::new("fuzz.toml"), text) {
        Ok(spec) => assert!(!spec.model.is_empty()),
        Err(e) => {
            let msg = e.to_string();
            assert!(msg.starts_with("error: fuzz.toml"), "{msg}");
        }
    }
}

fn extreme_number() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("0".to_string()),
        Just("-0.0".to_string()),
        Just("1e308".to_string()),
        Just("-1e308".to_string()),
        Just("5e-324".to_string()),
        Just("nan".to_string()),
        Just("-inf".to_string()),
        Just("9223372036854775807".to_string()),
        Just("\"text\"".to_string()),
        Just("[]".to_string()),
        Just("{}".to_string()),
        any::<f64>().prop_map(|v| format!("{v:?}")),
        (-1.0..1.0f64).prop_map(|v| format!("{v}")),
    ]
}

use arcsynth_tests::number_spans;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn arbitrary_text_never_panics(text in ".{0,400}") {
        load(text);
    }

    #[test]
    fn token_soup_never_panics(tokens in prop::collection::vec(prop_oneof![
        Just("["), Just("]"), Just("[["), Just("]]"), Just("{"), Just("}"), Just("="), Just(","), Just("\n"),
        Just("name"), Just("fuzzy"), Just("x"), Just("values"), Just("breaks"), Just("terms"), Just("rise"),
        Just("\"paper\""), Just("0.1"), Just("-1"), Just("nan"), Just("."), Just("workspace"), Just("#"),
    ], 0..80)) {
        load(tokens.concat());
    }

    #[test]
    fn mutated_numbers_never_panic(picks in prop::collection::vec((any::<prop::sample::Index>(), extreme_number()), 1..4)) {
        let mut text = base();
        for (idx, replacement) in picks {
            let spans = number_spans(&text);
            let (a, b) = spans[idx.index(spans.len())];
            text.replace_range(a..b, &replacement);
        }
        load(text);
    }

    #[test]
    fn mutated_lines_never_panic(ops in prop::collection::vec((any::<prop::sample::Index>(), 0..3u8), 1..6)) {
        let mut lines: Vec<String> = base().lines().map(str::to_string).collect();
        for (idx, op) in ops {
            if lines.is_empty() { break; }
            let i = idx.index(lines.len());
            match op {
                0 => { lines.remove(i); }
                1 => { let l = lines[i].clone(); lines.insert(i, l); }
                _ => { let l = lines[i].clone(); lines[i] = l.chars().rev().collect(); }
            }
        }
        load(lines.join("\n"));
    }

    #[test]
    fn spliced_bytes_never_panic(at in any::<prop::sample::Index>(), len in 0..20usize, insert in ".{0,12}") {
        let text = base();
        let mut cut = at.index(text.len());
        while !text.is_char_boundary(cut) { cut -= 1; }
        let mut end = (cut + len).min(text.len());
        while !text.is_char_boundary(end) { end -= 1; }
        let mut t = text.clone();
        t.replace_range(cut..end.max(cut), &insert);
        load(t);
    }
}
