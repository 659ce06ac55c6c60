//! The part of a file before the data: `#` lines (version, metadata) and the column header.

use std::collections::HashMap;
use std::collections::hash_map::Entry;
use std::io::BufRead;

use crate::record::{COLUMN_RESERVED, META_KEY_RESERVED, name_problem};
use crate::error::{Location, RecordError};
use crate::record::{ABA_LEFT, ABA_RIGHT, FORCE_LEFT, FORCE_RIGHT, SPEED, TIME};
use crate::side::Side;

/// What the `#` lines said, and the header line.
pub(crate) struct Preamble {
    /// `key = value` pairs, file order, trimmed.
    pub metadata: Vec<(String, String)>,
    /// Each key, ASCII lower case, to its pair's index in `metadata` and its 1-based line.
    index: HashMap<String, (usize, usize)>,
    /// 1-based line number of the header.
    pub header_line: usize,
    /// The header line as read, with its line end.
    pub header: String,
}

impl Preamble {
    /// A metadata value (ASCII case-insensitive key) and its line.
    pub fn find(&self, key: &str) -> Option<(&str, usize)> {
        let &(i, line) = self.index.get(&key.to_ascii_lowercase())?;
        Some((self.metadata[i].1.as_str(), line))
    }
}

/// Reads the `#` and blank lines up to the header (the first other line), and the header
/// line. A `#` line is the version line (`# weldcheck-record v1`), a `key = value` pair, or a
/// comment (ignored). Lines end at LF (CR-only text arrives with LF already).
pub(crate) fn scan_preamble(
    input: &mut impl BufRead,
    name: &str,
    read_error: impl Fn(std::io::Error) -> RecordError,
) -> Result<Preamble, RecordError> {
    let mut pre = Preamble {
        metadata: Vec::new(),
        index: HashMap::new(),
        header_line: 0,
        header: String::new(),
    };
    let mut any_comment = false;
    let mut chunk = String::new();
    for line_no in 1.. {
        chunk.clear();
        match input.read_line(&mut chunk) {
            Ok(0) => break,
            Ok(_) => {}
            Err(e) => return Err(read_error(e)),
        }
        let line = chunk.trim();
        if let Some(comment) = line.strip_prefix('#') {
            any_comment = true;
            read_comment(&mut pre, comment.trim(), Location::line(name, line_no))?;
        } else if !line.is_empty() {
            pre.header_line = line_no;
            pre.header = chunk;
            return Ok(pre);
        }
    }
    let at = Location::file(name);
    Err(if any_comment {
        RecordError::NoHeader { at }
    } else {
        RecordError::Empty { at }
    })
}

fn read_comment(pre: &mut Preamble, comment: &str, at: Location) -> Result<(), RecordError> {
    const MAGIC: &str = "weldcheck-record";
    let is_version = comment.len() >= MAGIC.len()
        && comment.is_char_boundary(MAGIC.len())
        && comment[..MAGIC.len()].eq_ignore_ascii_case(MAGIC)
        && comment[MAGIC.len()..]
            .chars()
            .next()
            .is_none_or(char::is_whitespace);
    if is_version {
        let version = comment[MAGIC.len()..].trim();
        if !version.eq_ignore_ascii_case("v1") {
            return Err(RecordError::Version {
                at,
                found: version.to_string(),
            });
        }
        return Ok(());
    }
    let Some((key, value)) = comment.split_once('=') else {
        return Ok(());
    };
    let (key, value) = (key.trim(), value.trim());
    if key.is_empty() {
        return Ok(());
    }
    if let Some(problem) = meta_key_problem(key) {
        return Err(RecordError::BadMetaKey { at, key: key.to_string(), problem });
    }
    if value.contains(['\r', '\n']) {
        return Err(RecordError::BadMetaValue { at, key: key.to_string(), value: value.to_string() });
    }
    let line = at.line.unwrap_or(0);
    match pre.index.entry(key.to_ascii_lowercase()) {
        Entry::Occupied(first) => Err(RecordError::DuplicateMeta {
            at,
            key: key.to_string(),
            first: first.get().1,
        }),
        Entry::Vacant(slot) => {
            slot.insert((pre.metadata.len(), line));
            pre.metadata.push((key.to_string(), value.to_string()));
            Ok(())
        }
    }
}

/// Why a metadata key could not be written back as it is read, if it could not: the writer's
/// rule ([`Record::check`](crate::Record::check)), so what is read can be written.
fn meta_key_problem(key: &str) -> Option<&'static str> {
    if let Some(problem) = name_problem(key, META_KEY_RESERVED) {
        Some(problem)
    } else if key.to_ascii_lowercase().starts_with("weldcheck-record") {
        Some("would read as the version line")
    } else {
        None
    }
}

/// What a column holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Role {
    Time,
    Aba(Side),
    Force(Side),
    Speed,
    Extra,
}

/// The header: names as written (trimmed, unquoted) and their roles.
pub(crate) struct Columns {
    pub names: Vec<String>,
    pub roles: Vec<Role>,
}

impl Columns {
    pub fn index_of(&self, role: Role) -> Option<usize> {
        self.roles.iter().position(|&r| r == role)
    }
}

/// Trims a field and removes one pair of surrounding quotes (for `a, "1.5"`, where the CSV
/// layer keeps quotes that follow a space).
pub(crate) fn clean(field: &str) -> &str {
    let t = field.trim();
    match t.strip_prefix('"').and_then(|t| t.strip_suffix('"')) {
        Some(inner) => inner.trim(),
        None => t,
    }
}

/// The delimiter a single field seems to be split by, if it holds one (`;`, tab, `|`, spaces).
pub(crate) fn foreign_delimiter(field: &str) -> Option<&'static str> {
    let t = field.trim();
    if t.contains(';') {
        Some("';'")
    } else if t.contains('\t') {
        Some("a tab")
    } else if t.contains('|') {
        Some("'|'")
    } else if t.contains(' ') {
        Some("spaces")
    } else {
        None
    }
}

/// Finds the columns by name (case-insensitive, trimmed, any order).
pub(crate) fn map_columns(
    fields: &csv::StringRecord,
    at: &Location,
) -> Result<Columns, RecordError> {
    if fields.len() == 1
        && let Some(found) = foreign_delimiter(&fields[0])
    {
        return Err(RecordError::Delimiter {
            at: at.clone(),
            found: found.to_string(),
            detail: "the header has one column".to_string(),
        });
    }
    let mut names = Vec::with_capacity(fields.len());
    let mut roles = Vec::with_capacity(fields.len());
    // Each name seen, ASCII lower case, to its 0-based column.
    let mut seen: HashMap<String, usize> = HashMap::with_capacity(fields.len());
    for (index, field) in fields.iter().enumerate() {
        let name = clean(field);
        if name.is_empty() {
            return Err(RecordError::EmptyColumnName {
                at: at.clone(),
                index: index + 1,
            });
        }
        if let Some(problem) = name_problem(name, COLUMN_RESERVED) {
            return Err(RecordError::BadColumnName {
                at: at.clone(),
                index: index + 1,
                found: name.to_string(),
                problem,
            });
        }
        let lower = name.to_ascii_lowercase();
        if let Some(&first) = seen.get(&lower) {
            return Err(RecordError::DuplicateColumn {
                at: at.clone(),
                column: name.to_string(),
                first: first + 1,
                second: index + 1,
            });
        }
        roles.push(match lower.as_str() {
            TIME => Role::Time,
            ABA_LEFT => Role::Aba(Side::Left),
            ABA_RIGHT => Role::Aba(Side::Right),
            FORCE_LEFT => Role::Force(Side::Left),
            FORCE_RIGHT => Role::Force(Side::Right),
            SPEED => Role::Speed,
            _ => Role::Extra,
        });
        seen.insert(lower, index);
        names.push(name.to_string());
    }
    let cols = Columns { names, roles };
    let missing = |column: &str| RecordError::MissingColumn {
        at: at.clone(),
        column: column.to_string(),
        found: cols.names.join(", "),
    };
    if cols.index_of(Role::Time).is_none() {
        return Err(missing(TIME));
    }
    if cols.index_of(Role::Aba(Side::Left)).is_none()
        && cols.index_of(Role::Aba(Side::Right)).is_none()
    {
        return Err(missing("aba_left or aba_right"));
    }
    Ok(cols)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn preamble_reads_version_metadata_and_comments() {
        let text = "# weldcheck-record v1\n\n# a note without equals\n#  speed_kmh = 300 \ntime_s,aba_left\n1,2\n";
        let mut input = text.as_bytes();
        let pre = scan_preamble(&mut input, "x.csv", |e| panic!("{e}")).unwrap();
        assert_eq!(
            pre.metadata,
            vec![("speed_kmh".to_string(), "300".to_string())]
        );
        assert_eq!(pre.find("SPEED_KMH"), Some(("300", 4)));
        assert_eq!(pre.header_line, 5);
        assert_eq!(pre.header, "time_s,aba_left\n");
        assert_eq!(input, b"1,2\n", "the rows are left to read");
    }

    #[test]
    fn clean_and_delimiters() {
        assert_eq!(clean(" \"1.5\" "), "1.5");
        assert_eq!(clean("\""), "\"");
        assert_eq!(foreign_delimiter("a;b"), Some("';'"));
        assert_eq!(foreign_delimiter("a\tb"), Some("a tab"));
        assert_eq!(foreign_delimiter("time_s"), None);
    }
}
