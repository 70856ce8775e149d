//! The SHA-256 a gains file and a generated module carry: of what the design depends on,
//! not of the spec file's bytes (specs/README.md, "What the hash covers").
//!
//! The spec is parsed as TOML, the tables only the simulation reads ([`SIMULATION_ONLY`])
//! are removed, and the rest is written in a canonical binary form that does not depend on
//! the TOML crate's printer: tables with their keys sorted by bytes, every string with its
//! length, integers and floats by their 64-bit patterns (so `0.1` and `0.10` are the same
//! number and `1` and `1.0` are not, as the parser reads them). Comments, layout and the
//! order of keys do not enter it.

use sha2::{Digest, Sha256};
use toml::Value;

/// The tables only `synth simulate` and `synth compare` read, as key paths: changing them
/// leaves a design's gains file valid.
pub const SIMULATION_ONLY: &[&[&str]] = &[&["simulation"], &["manipulator", "dynamics"]];

/// The design hash of a spec parsed as a TOML table (lowercase hex).
pub fn design_sha256(mut table: toml::Table) -> String {
    for path in SIMULATION_ONLY {
        remove(&mut table, path);
    }
    let mut bytes = Vec::new();
    encode_table(&table, &mut bytes);
    hex(&Sha256::digest(&bytes))
}

/// Lowercase hex of `bytes`.
pub fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

fn remove(table: &mut toml::Table, path: &[&str]) {
    match path {
        [] => {}
        [last] => {
            table.remove(*last);
        }
        [first, rest @ ..] => {
            if let Some(Value::Table(t)) = table.get_mut(*first) {
                remove(t, rest);
            }
        }
    }
}

fn encode_len(n: usize, out: &mut Vec<u8>) {
    out.extend((n as u64).to_le_bytes());
}

fn encode_str(s: &str, out: &mut Vec<u8>) {
    encode_len(s.len(), out);
    out.extend(s.as_bytes());
}

fn encode_table(t: &toml::Table, out: &mut Vec<u8>) {
    let mut keys: Vec<&String> = t.keys().collect();
    keys.sort_by(|a, b| a.as_bytes().cmp(b.as_bytes()));
    out.push(b't');
    encode_len(keys.len(), out);
    for k in keys {
        encode_str(k, out);
        encode(&t[k.as_str()], out);
    }
}

fn encode(v: &Value, out: &mut Vec<u8>) {
    match v {
        Value::String(s) => {
            out.push(b's');
            encode_str(s, out);
        }
        Value::Integer(i) => {
            out.push(b'i');
            out.extend(i.to_le_bytes());
        }
        Value::Float(f) => {
            out.push(b'f');
            // One pattern for every NaN, so the hash is a function of the value.
            let bits = if f.is_nan() {
                f64::NAN.to_bits()
            } else {
                f.to_bits()
            };
            out.extend(bits.to_le_bytes());
        }
        Value::Boolean(b) => out.extend([b'b', u8::from(*b)]),
        Value::Datetime(d) => {
            out.push(b'd');
            encode_str(&d.to_string(), out);
        }
        Value::Array(a) => {
            out.push(b'a');
            encode_len(a.len(), out);
            for x in a {
                encode(x, out);
            }
        }
        Value::Table(t) => encode_table(t, out),
    }
}

#[cfg(test)]
mod tests {
    use super::design_sha256;

    const SPEC: &str = "name = \"a\"\n[synthesis]\nsigma1 = 0.1\nsigma2 = 0.1\n[manipulator]\nd = 0.005\n[simulation]\nduration = 10.0\n";

    fn h(s: &str) -> String {
        design_sha256(toml::from_str(s).unwrap())
    }

    #[test]
    fn layout_comments_and_key_order_do_not_count() {
        let same = "name = 'a'\n[manipulator]\nd = 0.0050\n[synthesis]\nsigma2 = 0.1\nsigma1 = 1e-1 # same\n";
        assert_eq!(h(SPEC), h(same));
        // The same key in another table is another spec.
        let moved =
            "[manipulator]\nd = 0.005\n[synthesis]\nsigma1 = 0.1\nsigma2 = 0.1\nname = 'a'\n";
        assert_ne!(h(SPEC), h(moved));
    }

    #[test]
    fn simulation_tables_do_not_count() {
        let other = SPEC.replace("duration = 10.0", "duration = 20.0\nrtol = 1e-6");
        assert_eq!(h(SPEC), h(&other));
        let dynamics = format!("{SPEC}[manipulator.dynamics]\nfrequency_hz = 7.0\n");
        assert_eq!(h(SPEC), h(&dynamics));
        assert_eq!(
            h(SPEC),
            h(&SPEC.replace("[simulation]\nduration = 10.0\n", ""))
        );
    }

    #[test]
    fn design_fields_count() {
        for changed in [
            SPEC.replace("sigma1 = 0.1", "sigma1 = 0.2"),
            SPEC.replace("d = 0.005", "d = 0.006"),
            SPEC.replace("name = \"a\"", "name = \"b\""),
            SPEC.replace("sigma1 = 0.1", "sigma1 = 0.1\nintegral = false"),
        ] {
            assert_ne!(h(SPEC), h(&changed), "{changed}");
        }
        // A value's type is part of it, as the parser reads it.
        assert_ne!(h("[synthesis]\ngrid = 1\n"), h("[synthesis]\ngrid = 1.0\n"));
        // Keys and strings are length-prefixed: no two tables run together.
        assert_ne!(h("[a]\nbc = 1\n"), h("[ab]\nc = 1\n"));
    }
}
