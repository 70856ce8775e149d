//! Diagnostics for input files (task specs, gains files): every problem names the file,
//! the line and column, the field and what was expected.
//!
//! Semantic checks report a *field path* such as `fuzzy.y.breaks[1]`; [`locate`] finds
//! that field in the TOML source (through the `toml` crate's spans) so that the message
//! can point at it. Syntax and type errors come with a span from the parser, and
//! [`field_at`] names the field that span falls in.

use std::fmt;
use std::ops::Range;
use std::path::{Path, PathBuf};

use toml::Spanned;
use toml::de::{DeTable, DeValue};

/// One problem in a spec.
#[derive(Debug, Clone, PartialEq)]
pub struct Diagnostic {
    /// Dotted field path, e.g. `fuzzy.y.breaks[1]` (empty for the file as a whole).
    pub field: String,
    /// What is wrong and what was expected.
    pub message: String,
    /// Byte range in the source, when known.
    pub span: Option<Range<usize>>,
}

/// Whether an input could not be read at all or was read and is invalid.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InputKind {
    /// The file is missing, unreadable or not a file (exit 1, an I/O failure).
    Unreadable,
    /// The file was read and is invalid (exit 3).
    Invalid,
}

/// Everything wrong with one input file.
#[derive(Debug, Clone, PartialEq)]
pub struct InputError {
    /// Unreadable or invalid.
    pub kind: InputKind,
    /// The input file.
    pub file: PathBuf,
    /// Its text, when it could be read (for line numbers and snippets).
    pub source: Option<String>,
    /// The problems found, in source order.
    pub diagnostics: Vec<Diagnostic>,
}

/// Deserialises TOML text into `T`: a syntax or type error becomes a located
/// diagnostic, and so does every NaN or infinity anywhere in the document.
pub fn parse_toml<T: serde::de::DeserializeOwned>(
    path: &Path,
    source: &str,
) -> Result<T, InputError> {
    let fail = |diagnostics: Vec<Diagnostic>| InputError {
        kind: InputKind::Invalid,
        file: path.to_path_buf(),
        source: Some(source.to_string()),
        diagnostics,
    };
    let value: T = toml::from_str(source).map_err(|e| {
        let field = e
            .span()
            .map(|s| field_at(source, s.start))
            .unwrap_or_default();
        let message = e.message().trim_end().to_string();
        fail(vec![Diagnostic {
            field,
            message,
            span: e.span(),
        }])
    })?;
    let non_finite = non_finite_floats(source);
    if !non_finite.is_empty() {
        return Err(fail(
            non_finite
                .into_iter()
                .map(|(field, span)| Diagnostic {
                    field,
                    message: "expected a finite number, found NaN or infinity".into(),
                    span: Some(span),
                })
                .collect(),
        ));
    }
    Ok(value)
}

impl InputError {
    /// Problems at field paths of `source`, located.
    pub fn at_fields(file: &Path, source: &str, problems: Vec<(String, String)>) -> Self {
        let diagnostics = problems
            .into_iter()
            .map(|(field, message)| {
                let span = locate(source, &field);
                Diagnostic {
                    field,
                    message,
                    span,
                }
            })
            .collect();
        InputError {
            kind: InputKind::Invalid,
            file: file.to_path_buf(),
            source: Some(source.to_string()),
            diagnostics,
        }
    }

    /// The same error, keeping `source` (moved in, to avoid a copy).
    pub fn with_source(mut self, source: String) -> Self {
        self.source = Some(source);
        self
    }

    /// The process exit code: 1 for a file that cannot be read, 3 for an invalid one.
    pub fn exit_code(&self) -> i32 {
        match self.kind {
            InputKind::Unreadable => crate::exit::FAILURE,
            InputKind::Invalid => crate::exit::INVALID_SPEC,
        }
    }

    /// The problems as JSON: `{"status": "invalid" | "unreadable", "file": ..., "errors":
    /// [{"field", "line", "column", "message"}]}` (line and column 1-based, absent when
    /// the problem has no place in the file).
    pub fn to_json(&self) -> serde_json::Value {
        let errors: Vec<serde_json::Value> = self
            .diagnostics
            .iter()
            .map(|d| {
                let at = match (&self.source, &d.span) {
                    (Some(src), Some(span)) => Some(line_col(src, span.start)),
                    _ => None,
                };
                serde_json::json!({
                    "field": d.field,
                    "line": at.map(|a| a.0),
                    "column": at.map(|a| a.1),
                    "message": d.message,
                })
            })
            .collect();
        serde_json::json!({
            "status": match self.kind {
                InputKind::Unreadable => "unreadable",
                InputKind::Invalid => "invalid",
            },
            "file": self.file.to_string_lossy(),
            "errors": errors,
        })
    }

    /// An input that cannot be read (exit 1).
    pub fn unreadable(file: &Path, message: String) -> Self {
        InputError {
            kind: InputKind::Unreadable,
            ..InputError::whole_file(file, message)
        }
    }

    /// An error with one diagnostic not tied to a place in the source.
    pub fn whole_file(file: &Path, message: String) -> Self {
        InputError {
            kind: InputKind::Invalid,
            file: file.to_path_buf(),
            source: None,
            diagnostics: vec![Diagnostic {
                field: String::new(),
                message,
                span: None,
            }],
        }
    }
}

/// Largest input file read (bytes): a spec or gains file is a few kilobytes; anything
/// past this is refused before it is parsed (and `/dev/zero` is not read without end).
pub const MAX_INPUT_BYTES: u64 = 1 << 20;

/// Reads the input file `path` (`what` names it in errors: "spec", "gains"): refused when
/// missing or unreadable (exit 1), and when larger than [`MAX_INPUT_BYTES`] or not UTF-8
/// (exit 3). Reads at most one byte past the limit, whatever the file is.
pub fn read_input(path: &Path, what: &str) -> Result<String, InputError> {
    use std::io::Read as _;
    let file = std::fs::File::open(path)
        .map_err(|e| InputError::unreadable(path, format!("cannot read the {what} file: {e}")))?;
    if file.metadata().is_ok_and(|m| m.is_dir()) {
        return Err(InputError::unreadable(
            path,
            format!("cannot read the {what} file: it is a directory"),
        ));
    }
    let mut bytes = Vec::new();
    file.take(MAX_INPUT_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| InputError::unreadable(path, format!("cannot read the {what} file: {e}")))?;
    if bytes.len() as u64 > MAX_INPUT_BYTES {
        return Err(InputError::whole_file(
            path,
            format!(
                "expected a {what} file of at most {MAX_INPUT_BYTES} bytes, found a larger one"
            ),
        ));
    }
    String::from_utf8(bytes).map_err(|e| {
        InputError::whole_file(
            path,
            format!(
                "expected UTF-8 text, found an invalid byte at offset {}",
                e.utf8_error().valid_up_to()
            ),
        )
    })
}

pub use arcmath::text::{Num, out_of_range};

/// A path as messages print it: escaped ([`codegen::escape_text`]), so that a name holding
/// a newline or a terminal control sequence shows as text.
pub fn shown(path: &Path) -> String {
    codegen::escape_text(&path.to_string_lossy())
}

/// A user's string as messages quote it: escaped, in double quotes, cut after 80
/// characters.
pub fn quoted(s: &str) -> String {
    let cut: String = s.chars().take(80).collect();
    let more = if cut.len() < s.len() { "..." } else { "" };
    format!("\"{}{more}\"", codegen::escape_text(&cut))
}

/// 1-based line and column (in characters) of a byte offset.
pub fn line_col(source: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(source.len());
    let before = source.get(..offset).unwrap_or(source);
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let col = before.get(line_start..).map_or(0, |s| s.chars().count()) + 1;
    (line, col)
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let file = shown(&self.file);
        for (k, d) in self.diagnostics.iter().enumerate() {
            if k > 0 {
                writeln!(f)?;
            }
            let field = if d.field.is_empty() {
                String::new()
            } else {
                format!("field `{}`: ", d.field)
            };
            match (&self.source, &d.span) {
                (Some(src), Some(span)) => {
                    let (line, col) = line_col(src, span.start);
                    writeln!(f, "error: {file}:{line}:{col}: {field}{}", d.message)?;
                    let text = src.lines().nth(line - 1).unwrap_or("");
                    let width = src.get(span.clone()).map_or(1, |s| {
                        s.lines().next().map_or(1, |l| l.chars().count().max(1))
                    });
                    let gutter = line.to_string().len();
                    writeln!(f, "{:gutter$} |", "")?;
                    writeln!(f, "{line} | {text}")?;
                    write!(
                        f,
                        "{:gutter$} | {:pad$}{}",
                        "",
                        "",
                        "^".repeat(width),
                        pad = col - 1
                    )?;
                }
                _ => write!(f, "error: {file}: {field}{}", d.message)?,
            }
        }
        Ok(())
    }
}

impl std::error::Error for InputError {}

enum Seg<'a> {
    Key(&'a str),
    Index(usize),
}

fn segments(path: &str) -> Vec<Seg<'_>> {
    let mut out = Vec::new();
    for part in path.split('.').filter(|p| !p.is_empty()) {
        let (key, rest) = part.split_once('[').map_or((part, ""), |(k, r)| (k, r));
        if !key.is_empty() {
            out.push(Seg::Key(key));
        }
        for idx in rest.split('[') {
            if let Ok(i) = idx.trim_end_matches(']').parse() {
                out.push(Seg::Index(i));
            }
        }
    }
    out
}

/// The span of the field at `path` in `source`: the value's span when the field is there,
/// else the span of its deepest present ancestor's key (for a missing field).
pub fn locate(source: &str, path: &str) -> Option<Range<usize>> {
    let root = DeTable::parse(source).ok()?;
    let mut found: Option<Range<usize>> = None;
    let mut table: Option<&DeTable<'_>> = Some(root.get_ref());
    let mut array: Option<&toml::de::DeArray<'_>> = None;
    for seg in segments(path) {
        let value = match seg {
            Seg::Key(k) => {
                let Some(value) = table.and_then(|t| t.get(k)) else {
                    break;
                };
                value
            }
            Seg::Index(i) => {
                let Some(value) = array.and_then(|a| a.get(i)) else {
                    break;
                };
                value
            }
        };
        found = Some(value.span());
        (table, array) = match value.get_ref() {
            DeValue::Table(t) => (Some(t), None),
            DeValue::Array(a) => (None, Some(a)),
            _ => (None, None),
        };
    }
    found
}

/// The dotted path of the innermost field whose key or value contains `offset` (the
/// whole tree is searched: a `[table]` header's span covers only the header).
pub fn field_at(source: &str, offset: usize) -> String {
    fn covers(span: &Range<usize>, offset: usize) -> bool {
        span.start <= offset && offset <= span.end
    }
    fn walk(v: &DeValue<'_>, offset: usize, path: &str, best: &mut Option<(usize, String)>) {
        fn consider(
            best: &mut Option<(usize, String)>,
            span: Range<usize>,
            offset: usize,
            p: &str,
        ) {
            if covers(&span, offset) && best.as_ref().is_none_or(|(len, _)| span.len() <= *len) {
                *best = Some((span.len(), p.to_string()));
            }
        }
        match v {
            DeValue::Table(t) => {
                for (k, val) in t.iter() {
                    let p = if path.is_empty() {
                        k.get_ref().to_string()
                    } else {
                        format!("{path}.{}", k.get_ref())
                    };
                    consider(best, k.span(), offset, &p);
                    consider(best, val.span(), offset, &p);
                    walk(val.get_ref(), offset, &p, best);
                }
            }
            DeValue::Array(a) => {
                for (i, val) in a.iter().enumerate() {
                    let p = format!("{path}[{i}]");
                    consider(best, val.span(), offset, &p);
                    walk(val.get_ref(), offset, &p, best);
                }
            }
            _ => {}
        }
    }
    let mut best = None;
    if let Ok(root) = DeTable::parse(source) {
        walk(&DeValue::Table(root.into_inner()), offset, "", &mut best);
    }
    best.map(|(_, p)| p).unwrap_or_default()
}

/// Every float in the document that is NaN or infinite, as (path, span).
pub fn non_finite_floats(source: &str) -> Vec<(String, Range<usize>)> {
    fn walk(v: &Spanned<DeValue<'_>>, path: &str, out: &mut Vec<(String, Range<usize>)>) {
        match v.get_ref() {
            DeValue::Float(x) => {
                let s = x.as_str();
                if s.contains("nan") || s.contains("inf") {
                    out.push((path.to_string(), v.span()));
                }
            }
            DeValue::Table(t) => {
                for (k, val) in t.iter() {
                    let p = if path.is_empty() {
                        k.get_ref().to_string()
                    } else {
                        format!("{path}.{}", k.get_ref())
                    };
                    walk(val, &p, out);
                }
            }
            DeValue::Array(a) => {
                for (i, val) in a.iter().enumerate() {
                    walk(val, &format!("{path}[{i}]"), out);
                }
            }
            _ => {}
        }
    }
    let mut out = Vec::new();
    if let Ok(root) = DeTable::parse(source) {
        let span = root.span();
        walk(
            &Spanned::new(span, DeValue::Table(root.into_inner())),
            "",
            &mut out,
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const SRC: &str = "name = \"a\"\n[fuzzy.y]\nvalues = [0.0, 1.0]\nbreaks = [0.5]\n";

    #[test]
    fn locates_nested_fields_and_indices() {
        let span = locate(SRC, "fuzzy.y.breaks[0]").unwrap();
        assert_eq!(&SRC[span.clone()], "0.5");
        assert_eq!(line_col(SRC, span.start), (4, 11));
        let span = locate(SRC, "fuzzy.y.widths").unwrap();
        assert_eq!(
            line_col(SRC, span.start).0,
            2,
            "a missing field points at its table"
        );
        assert_eq!(field_at(SRC, SRC.find("1.0").unwrap()), "fuzzy.y.values[1]");
    }

    #[test]
    fn finds_non_finite_floats() {
        let bad = non_finite_floats("a = [1.0, nan]\n[b]\nc = -inf\n");
        let paths: Vec<_> = bad.iter().map(|(p, _)| p.as_str()).collect();
        assert_eq!(paths, ["a[1]", "b.c"]);
    }
}
