//! The line on which a CSV record starts, right for every line ending.
//!
//! The `csv` crate's [`csv::Position::line`] is not the line of the
//! record: it counts the `\n` bytes consumed so far, so a record of a CRLF
//! file (what Excel writes) is reported one line early, blank and comment
//! lines before a record are not counted, and a file with lone-`\r` line
//! ends is all "line 1". Its byte offset is exact, but points at the first
//! byte after the previous record, before the blank lines, comment lines
//! and the `\n` of a `\r\n` that the parser skips. [`LineIndex`] maps that
//! offset to the 1-based line of the record's first byte, counting `\n`,
//! `\r\n` and a lone `\r` each as one line end.
//!
//! Every CSV reader of the crate that reports a line uses it: the
//! measured-data reader ([`crate::measured`]), the fit's run tables, the
//! coefficient export's tables, the regeneration's level table and the
//! convergence study's `runs.csv`.

/// The UTF-8 byte-order mark.
const BOM: &[u8] = b"\xef\xbb\xbf";

/// Line starts of a text, for turning `csv` positions into line numbers.
#[derive(Debug, Clone)]
pub struct LineIndex<'a> {
    text: &'a [u8],
    /// Byte offset of the first byte of each line (the first is 0).
    starts: Vec<usize>,
    /// The comment byte the reader was built with, if any.
    comment: Option<u8>,
}

impl<'a> LineIndex<'a> {
    /// The index of `text`, as read by a `csv` reader whose comment byte is
    /// `comment` (`ReaderBuilder::comment`; lines starting with it are
    /// skipped by the reader, so a record never starts on one).
    pub fn new(text: &'a [u8], comment: Option<u8>) -> Self {
        let mut starts = vec![0];
        for (i, &b) in text.iter().enumerate() {
            let lone_cr = b == b'\r' && text.get(i + 1) != Some(&b'\n');
            if b == b'\n' || lone_cr {
                starts.push(i + 1);
            }
        }
        LineIndex {
            text,
            starts,
            comment,
        }
    }

    /// The 1-based line of the first byte of the record (or header) that
    /// `csv` reports at `pos`.
    pub fn line(&self, pos: &csv::Position) -> u64 {
        self.line_at(usize::try_from(pos.byte()).unwrap_or(usize::MAX))
    }

    /// The 1-based line of the record of a `csv` error, or 0 for an error
    /// without a position (an I/O error).
    pub fn error_line(&self, e: &csv::Error) -> u64 {
        e.position().map_or(0, |p| self.line(p))
    }

    /// The 1-based line of the first record byte at or after byte `at`:
    /// line ends, blank lines and comment lines are skipped, as the reader
    /// skips them.
    pub fn line_at(&self, at: usize) -> u64 {
        let mut p = at.min(self.text.len());
        if p < BOM.len() && self.text.starts_with(BOM) {
            p = BOM.len(); // the reader drops a UTF-8 byte-order mark
        }
        loop {
            while p < self.text.len() && matches!(self.text[p], b'\r' | b'\n') {
                p += 1;
            }
            let line_start = self.starts.binary_search(&p).is_ok()
                || (p == BOM.len() && self.text.starts_with(BOM));
            match (self.comment, self.text.get(p)) {
                (Some(c), Some(&b)) if b == c && line_start => {
                    while p < self.text.len() && !matches!(self.text[p], b'\r' | b'\n') {
                        p += 1;
                    }
                }
                _ => break,
            }
        }
        self.starts.partition_point(|&s| s <= p) as u64
    }

    /// The 1-based line of the last byte before `end` that is not a line
    /// end (a record's last line, with `end` the position after it).
    pub fn last_line_before(&self, end: usize) -> u64 {
        let mut p = end.min(self.text.len());
        while p > 0 && matches!(self.text[p - 1], b'\r' | b'\n') {
            p -= 1;
        }
        self.starts.partition_point(|&s| s < p).max(1) as u64
    }
}

/// What a `csv` error says, without the crate's own position (whose line
/// number is the unreliable one): a row's field count against the header's,
/// a field that is not UTF-8, a field that does not deserialize; other
/// errors as `csv` words them.
pub fn error_message(e: &csv::Error) -> String {
    match e.kind() {
        csv::ErrorKind::UnequalLengths {
            expected_len, len, ..
        } => format!("{len} fields, the header has {expected_len}"),
        csv::ErrorKind::Utf8 { err, .. } => format!("not UTF-8 text (field {})", err.field() + 1),
        csv::ErrorKind::Deserialize { err, .. } => err.to_string(),
        _ => e.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::LineIndex;

    /// The line of every record and of the field-count error, for `text`
    /// read with `#` comments.
    fn lines(text: &str) -> Vec<u64> {
        let idx = LineIndex::new(text.as_bytes(), Some(b'#'));
        let mut rdr = csv::ReaderBuilder::new()
            .comment(Some(b'#'))
            .from_reader(text.as_bytes());
        let mut out = vec![idx.line(rdr.headers().unwrap().position().unwrap())];
        for r in rdr.records() {
            out.push(match r {
                Ok(r) => idx.line(r.position().unwrap()),
                Err(e) => idx.error_line(&e),
            });
        }
        out
    }

    #[test]
    fn every_line_ending_gives_the_same_lines() {
        let lf = "# note\na,b\n1,2\n\n# c\n3,4\n5\n";
        let want = vec![2, 3, 6, 7];
        assert_eq!(lines(lf), want);
        assert_eq!(lines(&lf.replace('\n', "\r\n")), want);
        // lone-`\r` line ends (no comments: `csv` ends a comment at `\n` only)
        assert_eq!(lines("a,b\r1,2\r\r3,4\r5\r"), vec![1, 2, 4, 5]);
        // a quoted field with a line break: the next record starts after it
        assert_eq!(lines("a,b\r\n1,\"x\r\ny\"\r\n3,4\r\n"), vec![1, 2, 4]);
        // leading blank lines before the header, a byte-order mark
        assert_eq!(lines("\u{feff}# c\r\na,b\r\n1,2\r\n"), vec![2, 3]);
        assert_eq!(lines("\n\r\na,b\n1,2\n"), vec![3, 4]);
    }

    #[test]
    fn the_last_line_of_a_span() {
        let t = "a,b\r\n1,\"x\r\ny\"\r\n3,4";
        let idx = LineIndex::new(t.as_bytes(), None);
        assert_eq!(idx.last_line_before(t.find("3,4").unwrap()), 3);
        assert_eq!(idx.last_line_before(t.len()), 4);
        assert_eq!(idx.last_line_before(0), 1);
    }
}
