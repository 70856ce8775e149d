//! Fixed-size arrays read exactly: `toml`'s deserializer fills a `[f64; 3]` from the first
//! three entries of a longer array and drops the rest silently, so a spec's
//! `initial = [0.06, 0.06, 0.03, 99]` would be accepted. Fields of a fixed size use
//! `#[serde(deserialize_with = "crate::exact::de")]`, which rejects an array that is too
//! short or too long with serde's `invalid length` error (located by [`crate::diag`]).

use std::fmt;
use std::marker::PhantomData;

use serde::Deserializer;
use serde::de::{self, DeserializeSeed, SeqAccess, Visitor};

/// A value whose arrays are read with their exact lengths.
pub trait Exact: Sized {
    /// Reads `Self` from `d`.
    fn read<'de, D: Deserializer<'de>>(d: D) -> Result<Self, D::Error>;
}

/// `deserialize_with` entry point.
pub fn de<'de, D: Deserializer<'de>, T: Exact>(d: D) -> Result<T, D::Error> {
    T::read(d)
}

impl Exact for f64 {
    fn read<'de, D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        serde::Deserialize::deserialize(d)
    }
}

struct Seed<T>(PhantomData<T>);

impl<'de, T: Exact> DeserializeSeed<'de> for Seed<T> {
    type Value = T;
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<T, D::Error> {
        T::read(d)
    }
}

struct ArrayVisitor<T, const N: usize>(PhantomData<T>);

impl<'de, T: Exact + Copy + Default, const N: usize> Visitor<'de> for ArrayVisitor<T, N> {
    type Value = [T; N];

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "an array of exactly {N} elements")
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<[T; N], A::Error> {
        let mut out = [T::default(); N];
        for (k, slot) in out.iter_mut().enumerate() {
            *slot = seq
                .next_element_seed(Seed(PhantomData))?
                .ok_or_else(|| de::Error::invalid_length(k, &self))?;
        }
        let mut extra = 0;
        while seq.next_element::<de::IgnoredAny>()?.is_some() {
            extra += 1;
        }
        if extra > 0 {
            return Err(de::Error::invalid_length(N + extra, &self));
        }
        Ok(out)
    }
}

impl<T: Exact + Copy + Default, const N: usize> Exact for [T; N]
where
    [T; N]: Default,
{
    fn read<'de, D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_seq(ArrayVisitor::<T, N>(PhantomData))
    }
}

struct OptionVisitor<T>(PhantomData<T>);

impl<'de, T: Exact> Visitor<'de> for OptionVisitor<T> {
    type Value = Option<T>;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("an optional value")
    }

    fn visit_none<E: de::Error>(self) -> Result<Self::Value, E> {
        Ok(None)
    }

    fn visit_some<D: Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        T::read(d).map(Some)
    }
}

impl<T: Exact> Exact for Option<T> {
    fn read<'de, D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_option(OptionVisitor(PhantomData))
    }
}

struct VecVisitor<T>(PhantomData<T>);

impl<'de, T: Exact> Visitor<'de> for VecVisitor<T> {
    type Value = Vec<T>;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("an array")
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Vec<T>, A::Error> {
        let mut out = Vec::new();
        while let Some(v) = seq.next_element_seed(Seed(PhantomData))? {
            out.push(v);
        }
        Ok(out)
    }
}

impl<T: Exact> Exact for Vec<T> {
    fn read<'de, D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_seq(VecVisitor(PhantomData))
    }
}

#[cfg(test)]
mod tests {
    use serde::Deserialize;

    #[derive(Debug, Deserialize)]
    struct T {
        #[serde(deserialize_with = "super::de")]
        v: [f64; 3],
        #[serde(default, deserialize_with = "super::de")]
        m: Option<[[f64; 3]; 3]>,
        #[serde(default, deserialize_with = "super::de")]
        list: Vec<[[f64; 3]; 3]>,
    }

    fn parse(s: &str) -> Result<T, String> {
        toml::from_str(s).map_err(|e| e.message().to_string())
    }

    #[test]
    fn exact_lengths_pass() {
        let t = parse("v = [1, 2, 3]\nm = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]").unwrap();
        assert_eq!(t.v, [1.0, 2.0, 3.0]);
        assert_eq!(t.m.unwrap()[2][2], 1.0);
        assert!(t.list.is_empty());
    }

    #[test]
    fn too_long_and_too_short_fail() {
        for bad in [
            "v = [1, 2, 3, 4]",
            "v = [1, 2]",
            "v = [1, 2, 3]\nm = [[1, 0, 0], [0, 1, 0], [0, 0, 1], [0, 0, 0]]",
            "v = [1, 2, 3]\nm = [[1, 0, 0], [0, 1, 0], [0, 0, 1, 5]]",
            "v = [1, 2, 3]\nlist = [[[1, 0, 0], [0, 1], [0, 0, 1]]]",
        ] {
            let e = parse(bad).unwrap_err();
            assert!(e.contains("invalid length"), "{bad}: {e}");
        }
    }
}
