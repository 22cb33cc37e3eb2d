//! One section of the report: the paper's claim, our figures (a table and images), the claims
//! judged. The Markdown, the HTML and the JSON are all written from these.

use serde::Serialize;

use super::claim::Claim;

/// A table of figures: a header and rows of cells (text, or numbers written by [`num`]).
#[derive(Clone, Debug, Default, Serialize)]
pub struct Table {
    /// Column names.
    pub header: Vec<String>,
    /// Rows, each as many cells as the header.
    pub rows: Vec<Vec<String>>,
}

impl Table {
    /// An empty table with these columns.
    pub fn new(header: &[&str]) -> Self {
        Self {
            header: header.iter().map(|s| s.to_string()).collect(),
            rows: Vec::new(),
        }
    }

    /// Adds a row.
    pub fn row(&mut self, cells: Vec<String>) {
        self.rows.push(cells);
    }
}

/// One section: a figure or table of the paper, or a claim of its text.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Section {
    /// Its anchor, e.g. `fig1`.
    pub id: String,
    /// Its heading.
    pub title: String,
    /// What the paper shows or claims, with its figure, in our words.
    pub paper: String,
    /// What we did and where our setting differs.
    pub ours: String,
    /// Our figures.
    pub table: Table,
    /// PNGs beside the report (file names).
    pub images: Vec<String>,
    /// The claims judged, with their verdicts.
    pub claims: Vec<Claim>,
}

/// A number as every part of the report writes it (the JSON keeps it in full): 4 decimals
/// below 1, 3 below 100, 1 above.
pub fn num(x: f64) -> String {
    if !x.is_finite() {
        return "n/a".to_string();
    }
    match x.abs() {
        a if a >= 100.0 => format!("{x:.1}"),
        a if a >= 1.0 => format!("{x:.3}"),
        _ => format!("{x:.4}"),
    }
}

/// `Some` number by [`num`], `None` as "n/a".
pub fn opt(x: Option<f64>) -> String {
    x.map_or_else(|| "n/a".to_string(), num)
}

/// The geometric mean (1 of nothing).
pub fn geomean(v: &[f64]) -> f64 {
    if v.is_empty() {
        return 1.0;
    }
    (v.iter().map(|x| x.ln()).sum::<f64>() / v.len() as f64).exp()
}
