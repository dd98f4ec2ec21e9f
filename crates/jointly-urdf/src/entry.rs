//! One `[[constraint]]` table of a model file with the position of every
//! key kept, so that a parser (built-in or registered by a user crate) can
//! read typed values and give errors that name the file, the line and the
//! key.

use toml::Spanned;
use toml::de::{DeTable, DeValue};

use crate::error::{LoadError, LoadErrorKind, line_of};

/// A table of a model file (a `[[constraint]]`, or an inline table in it
/// such as `input = { … }`), read-only, with the span of every key.
#[derive(Debug, Clone, Copy)]
pub struct Entry<'a> {
    table: &'a DeTable<'a>,
    start: usize,
    text: &'a str,
    file: &'a str,
}

/// A number read from an [`Entry`], with its line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Number {
    /// The value (finite).
    pub value: f64,
    /// 1-based line.
    pub line: usize,
}

impl<'a> Entry<'a> {
    pub(crate) fn new(table: &'a DeTable<'a>, start: usize, text: &'a str, file: &'a str) -> Self {
        Self {
            table,
            start,
            text,
            file,
        }
    }

    /// The line where the table starts.
    pub fn line(&self) -> usize {
        line_of(self.text, self.start)
    }

    /// The line of `key`, or of the table when the key is absent.
    pub fn key_line(&self, key: &str) -> usize {
        self.find(key)
            .map_or_else(|| self.line(), |(k, _)| line_of(self.text, k.span().start))
    }

    /// An error at the line of `key` (or of the table).
    pub fn error(&self, key: Option<&str>, kind: LoadErrorKind) -> LoadError {
        let line = key.map_or_else(|| self.line(), |k| self.key_line(k));
        LoadError::at(self.file, Some(line), kind)
    }

    /// An error at a given line.
    pub fn error_at(&self, line: usize, kind: LoadErrorKind) -> LoadError {
        LoadError::at(self.file, Some(line), kind)
    }

    /// The file name (for messages).
    pub fn file(&self) -> &str {
        self.file
    }

    /// Every key of the table with its line, in file order.
    pub fn keys(&self) -> Vec<(&'a str, usize)> {
        let mut keys: Vec<(&str, usize)> = self
            .table
            .iter()
            .map(|(k, _)| (k.get_ref().as_ref(), k.span().start))
            .collect();
        keys.sort_by_key(|(_, at)| *at);
        keys.into_iter()
            .map(|(k, at)| (k, line_of(self.text, at)))
            .collect()
    }

    /// True when `key` is present.
    pub fn has(&self, key: &str) -> bool {
        self.find(key).is_some()
    }

    fn find(
        &self,
        key: &str,
    ) -> Option<(
        &'a Spanned<toml::de::DeString<'a>>,
        &'a Spanned<DeValue<'a>>,
    )> {
        self.table.iter().find(|(k, _)| k.get_ref().as_ref() == key)
    }

    fn wrong_type(&self, key: &str, expected: &str, value: &Spanned<DeValue<'_>>) -> LoadError {
        let found = match value.get_ref() {
            DeValue::String(_) => "a string",
            DeValue::Integer(_) => "an integer",
            DeValue::Float(_) => "a float",
            DeValue::Boolean(_) => "a boolean",
            DeValue::Datetime(_) => "a date",
            DeValue::Array(_) => "an array",
            DeValue::Table(_) => "a table",
        };
        LoadError::at(
            self.file,
            Some(line_of(self.text, value.span().start)),
            LoadErrorKind::Toml(format!("key '{key}' must be {expected}, found {found}")),
        )
    }

    /// A string value, with its line.
    ///
    /// # Errors
    /// The key holds another type.
    pub fn str(&self, key: &str) -> Result<Option<(&'a str, usize)>, LoadError> {
        let Some((_, v)) = self.find(key) else {
            return Ok(None);
        };
        match v.get_ref() {
            DeValue::String(s) => Ok(Some((s.as_ref(), line_of(self.text, v.span().start)))),
            _ => Err(self.wrong_type(key, "a string", v)),
        }
    }

    /// A number (integer or float), with its line; `item` names the
    /// table in the non-finite error (`constraint on joint 'j2'`).
    ///
    /// # Errors
    /// Another type, or a NaN/inf value.
    pub fn number(&self, key: &str, item: &str) -> Result<Option<Number>, LoadError> {
        let Some((_, v)) = self.find(key) else {
            return Ok(None);
        };
        self.number_value(key, item, v).map(Some)
    }

    fn number_value(
        &self,
        key: &str,
        item: &str,
        v: &Spanned<DeValue<'_>>,
    ) -> Result<Number, LoadError> {
        let line = line_of(self.text, v.span().start);
        let value = match v.get_ref() {
            DeValue::Integer(i) => i.as_str().replace('_', "").parse::<f64>().ok(),
            DeValue::Float(f) => parse_float(f.as_str()),
            _ => return Err(self.wrong_type(key, "a number", v)),
        };
        match value {
            Some(x) if x.is_finite() => Ok(Number { value: x, line }),
            _ => Err(LoadError::at(
                self.file,
                Some(line),
                LoadErrorKind::NonFinite {
                    item: item.to_string(),
                    field: format!("value for key '{key}'"),
                },
            )),
        }
    }

    /// An array of numbers, with the line of the key.
    ///
    /// # Errors
    /// Another type, or a NaN/inf element.
    pub fn numbers(&self, key: &str, item: &str) -> Result<Option<(Vec<f64>, usize)>, LoadError> {
        let Some((k, v)) = self.find(key) else {
            return Ok(None);
        };
        let DeValue::Array(a) = v.get_ref() else {
            return Err(self.wrong_type(key, "an array of numbers", v));
        };
        let mut out = Vec::with_capacity(a.len());
        for x in a.iter() {
            out.push(self.number_value(key, item, x)?.value);
        }
        Ok(Some((out, line_of(self.text, k.span().start))))
    }

    /// An array of strings, with the line of the key.
    ///
    /// # Errors
    /// Another type.
    pub fn strings(&self, key: &str) -> Result<Option<(Vec<&'a str>, usize)>, LoadError> {
        let Some((k, v)) = self.find(key) else {
            return Ok(None);
        };
        let DeValue::Array(a) = v.get_ref() else {
            return Err(self.wrong_type(key, "an array of strings", v));
        };
        let mut out = Vec::with_capacity(a.len());
        for x in a.iter() {
            match x.get_ref() {
                DeValue::String(s) => out.push(s.as_ref()),
                _ => return Err(self.wrong_type(key, "an array of strings", x)),
            }
        }
        Ok(Some((out, line_of(self.text, k.span().start))))
    }

    /// An inline table (`input = { … }`).
    ///
    /// # Errors
    /// Another type.
    pub fn table(&self, key: &str) -> Result<Option<Entry<'a>>, LoadError> {
        let Some((_, v)) = self.find(key) else {
            return Ok(None);
        };
        match v.get_ref() {
            DeValue::Table(t) => Ok(Some(Entry::new(t, v.span().start, self.text, self.file))),
            _ => Err(self.wrong_type(key, "a table", v)),
        }
    }

    /// An array of inline tables (`sources = [{ … }, …]`).
    ///
    /// # Errors
    /// Another type.
    pub fn tables(&self, key: &str) -> Result<Option<Vec<Entry<'a>>>, LoadError> {
        let Some((_, v)) = self.find(key) else {
            return Ok(None);
        };
        let DeValue::Array(a) = v.get_ref() else {
            return Err(self.wrong_type(key, "an array of tables", v));
        };
        let mut out = Vec::with_capacity(a.len());
        for x in a.iter() {
            match x.get_ref() {
                DeValue::Table(t) => out.push(Entry::new(t, x.span().start, self.text, self.file)),
                _ => return Err(self.wrong_type(key, "an array of tables", x)),
            }
        }
        Ok(Some(out))
    }
}

/// TOML float syntax to f64 (`nan`, `inf`, `1_000.5`, `+1e3`).
fn parse_float(s: &str) -> Option<f64> {
    let t = s.replace('_', "");
    match t.as_str() {
        "nan" | "+nan" | "-nan" => Some(f64::NAN),
        "inf" | "+inf" => Some(f64::INFINITY),
        "-inf" => Some(f64::NEG_INFINITY),
        _ => t.parse().ok(),
    }
}
