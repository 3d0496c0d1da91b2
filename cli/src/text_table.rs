//! Aligned plain-text tables for human output.

/// How a column lines up.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Align {
    Left,
    Right,
}

/// A table: a header and rows of cells, printed with two spaces between
/// columns, each as wide as its widest cell.
#[derive(Debug, Clone)]
pub(crate) struct TextTable {
    columns: Vec<(String, Align)>,
    rows: Vec<Vec<String>>,
}

impl TextTable {
    pub(crate) fn new(columns: &[(&str, Align)]) -> Self {
        TextTable {
            columns: columns.iter().map(|(h, a)| (h.to_string(), *a)).collect(),
            rows: Vec::new(),
        }
    }

    pub(crate) fn row(&mut self, cells: Vec<String>) {
        self.rows.push(cells);
    }

    fn widths(&self) -> Vec<usize> {
        let mut w: Vec<usize> = self
            .columns
            .iter()
            .map(|(h, _)| h.chars().count())
            .collect();
        for row in &self.rows {
            for (i, cell) in row.iter().enumerate() {
                if i < w.len() {
                    w[i] = w[i].max(cell.chars().count());
                }
            }
        }
        w
    }

    fn line(&self, cells: &[String], widths: &[usize]) -> String {
        let mut out = String::new();
        for (i, cell) in cells.iter().enumerate() {
            let width = widths.get(i).copied().unwrap_or(0);
            let pad = width.saturating_sub(cell.chars().count());
            let align = self.columns.get(i).map_or(Align::Left, |c| c.1);
            if i > 0 {
                out.push_str("  ");
            }
            match align {
                Align::Left => {
                    out.push_str(cell);
                    if i + 1 < cells.len() {
                        out.push_str(&" ".repeat(pad));
                    }
                }
                Align::Right => {
                    out.push_str(&" ".repeat(pad));
                    out.push_str(cell);
                }
            }
        }
        out
    }

    /// The header line alone (for streams, printed once).
    pub(crate) fn header_with(&self, widths: &[usize]) -> String {
        let cells: Vec<String> = self.columns.iter().map(|c| c.0.clone()).collect();
        self.line(&cells, widths)
    }

    /// A row alone, with given widths (for streams).
    pub(crate) fn row_with(&self, cells: &[String], widths: &[usize]) -> String {
        self.line(cells, widths)
    }

    /// The whole table.
    pub(crate) fn render(&self) -> String {
        let widths = self.widths();
        let mut out = self.header_with(&widths);
        out.push('\n');
        for row in &self.rows {
            out.push_str(&self.line(row, &widths));
            out.push('\n');
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_line_up() {
        let mut t = TextTable::new(&[("name", Align::Left), ("deg", Align::Right)]);
        t.row(vec!["a".into(), "1.5".into()]);
        t.row(vec!["longer".into(), "-120.25".into()]);
        assert_eq!(
            t.render(),
            "name        deg\na           1.5\nlonger  -120.25\n"
        );
    }
}
