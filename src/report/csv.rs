//! CSV tables written by the `csv` crate: a field is quoted only when it must be (it holds
//! a comma, a quote or a line break), so a name such as `--external 'a,b'=DIR` stays one
//! field; lines end in `\n`.

/// A table being written.
pub struct Table {
    writer: csv::Writer<Vec<u8>>,
}

impl Table {
    /// A table with the comma-separated column names `header`.
    pub fn new(header: &str) -> Table {
        let mut t = Table {
            writer: csv::WriterBuilder::new()
                .terminator(csv::Terminator::Any(b'\n'))
                .from_writer(Vec::new()),
        };
        t.write(header.split(','));
        t
    }

    /// A row: its text fields (names, written as they are), then its numeric cells as
    /// formatted, in comma-separated groups (a number never holds a comma; an empty cell
    /// is an empty string between commas).
    pub fn row(&mut self, text: &[&str], numeric: &[&str]) {
        let cells = text
            .iter()
            .copied()
            .chain(numeric.iter().flat_map(|group| group.split(',')));
        self.write(cells);
    }

    fn write<'a>(&mut self, cells: impl Iterator<Item = &'a str>) {
        self.writer
            .write_record(cells)
            .expect("writing to memory cannot fail");
    }

    pub fn into_string(self) -> String {
        let bytes = self
            .writer
            .into_inner()
            .expect("writing to memory cannot fail");
        String::from_utf8(bytes).expect("the cells are UTF-8")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_with_commas_and_quotes_stay_one_field() {
        let mut t = Table::new("method,source,age,n");
        t.row(&["a,b", "say \"hi\""], &["1.5e-2,3"]);
        t.row(&["fmaps", "wolf0"], &[",7"]);
        let text = t.into_string();
        assert_eq!(
            text,
            "method,source,age,n\n\"a,b\",\"say \"\"hi\"\"\",1.5e-2,3\nfmaps,wolf0,,7\n"
        );
        let mut r = csv::Reader::from_reader(text.as_bytes());
        let first = r.records().next().unwrap().unwrap();
        assert_eq!(
            (&first[0], &first[1], first.len()),
            ("a,b", "say \"hi\"", 4)
        );
    }
}
