//! CSV text split into records with the `csv` crate, one behaviour for every CSV atoll reads
//! (the gazetteer tables and the atlas manifest): RFC 4180 quotes and doubled quotes, `\r\n`,
//! `\n` or a lone `\r` ending a record, a UTF-8 byte order mark skipped, rows of differing length
//! allowed, blank rows skipped, and a quote left open refused (the `csv` crate would read the
//! rest of the file into that field).

/// Why CSV text cannot be split into records.
#[derive(Debug, thiserror::Error)]
pub enum CsvRecordsError {
    /// The `csv` crate refused the text.
    #[error("{error}")]
    Syntax {
        /// 1-based line.
        line: usize,
        /// The CSV reader's error (shown as this error's message).
        error: csv::Error,
    },
    /// A quote is opened and never closed.
    #[error("a quoted field is not closed (add the closing \")")]
    OpenQuote {
        /// 1-based line of the record holding the open quote.
        line: usize,
    },
}

impl CsvRecordsError {
    /// The 1-based line concerned.
    pub fn line(&self) -> usize {
        match self {
            CsvRecordsError::Syntax { line, .. } | CsvRecordsError::OpenQuote { line } => *line,
        }
    }
}

/// Splits CSV text into records of fields; each record with its 1-based starting line. Fields
/// are not trimmed.
pub(crate) fn records(text: &str) -> Result<Vec<(usize, Vec<String>)>, CsvRecordsError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .from_reader(text.as_bytes());
    // 1-based line where a record starts. The reader's position is where it began reading the
    // record, before the previous record's line ending and any blank lines; its own line count
    // skips blank lines.
    let bytes = text.as_bytes();
    let start_of = |byte: u64| {
        let mut start = (byte as usize).min(bytes.len());
        while bytes.get(start).is_some_and(|b| matches!(b, b'\r' | b'\n')) {
            start += 1;
        }
        start
    };
    let line_at = |start: usize| 1 + bytes[..start].iter().filter(|&&b| b == b'\n').count();
    let mut out = Vec::new();
    let mut starts = Vec::new();
    for record in reader.records() {
        let record = record.map_err(|error| CsvRecordsError::Syntax {
            line: error.position().map_or(0, |p| line_at(start_of(p.byte()))),
            error,
        })?;
        let start = record.position().map_or(0, |p| start_of(p.byte()));
        starts.push(start);
        let fields: Vec<String> = record.iter().map(String::from).collect();
        if fields.iter().any(|f| !f.trim().is_empty()) {
            out.push((line_at(start), fields));
        }
    }
    // Well-formed CSV holds an even number of quotes before every record. The first record
    // after which the count stays odd holds the quote left open.
    let quotes_before = |at: usize| bytes[..at].iter().filter(|&&b| b == b'"').count();
    if quotes_before(bytes.len()) % 2 == 1 {
        let open = starts
            .iter()
            .rposition(|&s| quotes_before(s) % 2 == 0)
            .map_or(0, |i| starts[i]);
        return Err(CsvRecordsError::OpenQuote {
            line: line_at(open),
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn records_handle_quotes_crlf_and_bom() {
        let text = "\u{feff}a,b\r\n\"x, \"\"y\"\"\",2\r\n\r\n\"multi\nline\",3";
        let r = records(text).unwrap();
        assert_eq!(r.len(), 3);
        assert_eq!(r[0].1, vec!["a", "b"]);
        assert_eq!(r[1].1, vec!["x, \"y\"", "2"]);
        assert_eq!(r[2], (4, vec!["multi\nline".to_string(), "3".to_string()]));
        // A lone carriage return ends a record too.
        let r = records("a,b\rc,d\r").unwrap();
        assert_eq!(r.len(), 2);
        assert_eq!(r[1].1, vec!["c", "d"]);
    }

    #[test]
    fn an_open_quote_names_its_line() {
        let err = records("name,scene\nok,1\n\"a,x\nb,2\n").unwrap_err();
        assert!(
            matches!(err, CsvRecordsError::OpenQuote { line: 3 }),
            "{err}"
        );
        let err = records("name\nok\nfive 5'3\" tall\nb\nc\n").unwrap_err();
        assert_eq!(err.line(), 3, "{err}");
    }
}
