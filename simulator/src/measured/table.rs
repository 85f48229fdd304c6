//! The CSV layer of every measured-data file: a header and rows of trimmed
//! fields, each row with the line it starts on.
//!
//! Rules (the module docs of [`super`]): fields trimmed, `#` comment lines
//! and blank lines skipped, a byte-order mark dropped, quoted fields
//! allowed, a quote left open or a field holding a line break refused,
//! every row as long as the header, no column named twice (ignoring case;
//! unnamed columns, as trailing commas make, may repeat).

use std::path::Path;

use super::error::{field_error, MeasuredError};
use crate::csv_lines::{self, LineIndex};

/// A CSV file's header and rows.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Table {
    /// The column names, trimmed.
    pub header: Vec<String>,
    /// The line of the header.
    pub header_line: u64,
    /// The data rows in file order.
    pub rows: Vec<Row>,
}

/// One data row.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Row {
    /// 1-based line of the row.
    pub line: u64,
    /// Its fields, trimmed, one per column.
    pub fields: Vec<String>,
}

impl Table {
    /// Parses CSV text (`path` names it in errors).
    pub fn parse(path: &Path, text: &str) -> Result<Self, MeasuredError> {
        let lines = LineIndex::new(text.as_bytes(), Some(b'#'));
        let mut rdr = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .comment(Some(b'#'))
            .flexible(false)
            .from_reader(text.as_bytes());
        let head = rdr
            .headers()
            .map_err(|e| csv_error(path, &lines, &e))?
            .clone();
        let header_line = head.position().map_or(1, |p| lines.line(p));
        let header: Vec<String> = head.iter().map(str::to_string).collect();
        if header.iter().all(String::is_empty) {
            return Err(field_error(path, 0, "", "empty file (no header row)"));
        }
        check_quotes(path, &lines, text, 0, rdr.position(), &header)?;
        if let Some(d) = duplicate_column(&header) {
            return Err(field_error(
                path,
                header_line,
                d,
                format!(
                    "column `{d}` appears twice in the header (names are compared ignoring case)"
                ),
            ));
        }
        let mut rows = Vec::new();
        let mut rec = csv::StringRecord::new();
        loop {
            match rdr.read_record(&mut rec) {
                Ok(false) => break,
                Ok(true) => {}
                Err(e) => return Err(csv_error(path, &lines, &e)),
            }
            let start = rec.position().map_or(0, |p| p.byte());
            let fields: Vec<String> = rec.iter().map(str::to_string).collect();
            check_quotes(path, &lines, text, start, rdr.position(), &fields)?;
            rows.push(Row {
                line: rec.position().map_or(0, |p| lines.line(p)),
                fields,
            });
        }
        Ok(Table {
            header,
            header_line,
            rows,
        })
    }

    /// The index of column `name` (exact name), if present.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }

    /// The index of the required column `name`, or an error naming the
    /// header.
    pub fn required(&self, path: &Path, name: &str) -> Result<usize, MeasuredError> {
        self.column(name).ok_or_else(|| {
            field_error(
                path,
                self.header_line,
                name,
                format!(
                    "required column is missing (header: {})",
                    self.header.join(",")
                ),
            )
        })
    }
}

/// A `csv` error as a line-numbered [`MeasuredError`] (the crate's own
/// message carries its own, unreliable, line number).
fn csv_error(path: &Path, lines: &LineIndex, e: &csv::Error) -> MeasuredError {
    field_error(path, lines.error_line(e), "", csv_lines::error_message(e))
}

/// Refuses a record whose raw text (bytes `start` up to `end`) leaves a
/// quote open, or whose fields hold a line break (a quote opened and
/// closed lines later): the `csv` crate reads both without complaint, as
/// a field that swallows the rest of the line or of the file.
fn check_quotes(
    path: &Path,
    lines: &LineIndex,
    text: &str,
    start: u64,
    end: &csv::Position,
    fields: &[String],
) -> Result<(), MeasuredError> {
    let (s, e) = (
        usize::try_from(start).unwrap_or(usize::MAX),
        usize::try_from(end.byte()).unwrap_or(usize::MAX),
    );
    let raw = text.as_bytes().get(s..e.min(text.len())).unwrap_or(&[]);
    let open = raw.iter().filter(|&&b| b == b'"').count() % 2 == 1;
    let broken = fields.iter().any(|f| f.contains(['\n', '\r']));
    if open || broken {
        let line = lines.line_at(s);
        let last = lines.last_line_before(e);
        return Err(field_error(
            path,
            line,
            "",
            if last > line {
                format!("a quoted field is not closed on this line (it runs on to line {last})")
            } else {
                "a quoted field is not closed".to_string()
            },
        ));
    }
    Ok(())
}

/// The first non-empty column name that appears twice in `cols`, ignoring
/// case (`max_load_N` and `MAX_LOAD_N` would be one column to a reader);
/// empty names, as trailing commas make, may repeat.
fn duplicate_column(cols: &[String]) -> Option<&str> {
    cols.iter()
        .enumerate()
        .find(|(k, c)| !c.is_empty() && cols[..*k].iter().any(|d| d.eq_ignore_ascii_case(c)))
        .map(|(_, c)| c.as_str())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(t: &str) -> Result<Table, MeasuredError> {
        Table::parse(Path::new("t.csv"), t)
    }

    #[test]
    fn fields_are_trimmed_and_may_be_quoted() {
        let t = parse("a,b,c,d\n\"A, B\", 7.4 ,90,\"say \"\"hi\"\"\"\nx,,,\n").unwrap();
        assert_eq!(t.rows[0].fields, ["A, B", "7.4", "90", r#"say "hi""#]);
        assert_eq!(t.rows[1].fields, ["x", "", "", ""]);
        assert_eq!(t.rows[1].line, 3);
    }

    #[test]
    fn open_quotes_and_bad_rows_name_their_line() {
        let e = parse("a,b\n1,\"open\n2,3\n").unwrap_err().to_string();
        assert!(
            e.contains("line 2") && e.contains("line 3") && e.contains("not closed"),
            "{e}"
        );
        let e = parse("a,b\r\n1,2\r\n3,\"open").unwrap_err().to_string();
        assert!(e.contains("line 3") && e.contains("not closed"), "{e}");
        let e = parse("a,b\r\n1,2\r\n\r\n3\r\n").unwrap_err().to_string();
        assert!(
            e.contains("line 4") && e.contains("1 fields, the header has 2"),
            "{e}"
        );
        let e = parse("").unwrap_err().to_string();
        assert!(e.contains("empty file"), "{e}");
        let e = parse("a,B,A\n").unwrap_err().to_string();
        assert!(
            e.contains("line 1") && e.contains("`A` appears twice"),
            "{e}"
        );
        assert!(parse("a,b,,\n1,2,,\n").is_ok());
    }

    #[test]
    fn comments_blank_lines_and_a_bom() {
        let t = parse("\u{feff}# note\r\n\r\na,b\r\n# c\r\n1,2\r\n").unwrap();
        assert_eq!(t.header, ["a", "b"]);
        assert_eq!((t.header_line, t.rows[0].line), (3, 5));
    }
}
