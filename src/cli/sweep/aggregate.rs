//! A sweep's tables gathered: the same row of the same table over the seeds of one variant, each
//! numeric column as mean, spread (sample standard deviation), min and max.

use std::collections::BTreeMap;

use crate::cli::written::Table;

/// One table of one run: the file it came from (its name), its index in the file, and the table.
pub struct RunTable {
    pub file: String,
    pub index: usize,
    pub table: Table,
}

/// What a run of the sweep produced.
pub struct RunResult {
    pub variant: usize,
    pub seed: u64,
    pub tables: Vec<RunTable>,
}

/// One row of the summary: a variant, a table, a row's key cells, and one column's statistics.
#[derive(Clone, Debug, PartialEq)]
pub struct Stat {
    pub variant: usize,
    pub file: String,
    pub index: usize,
    pub key: Vec<String>,
    pub column: String,
    pub values: Vec<f64>,
    /// The seed of each value.
    pub seeds: Vec<u64>,
}

impl Stat {
    pub fn n(&self) -> usize {
        self.values.len()
    }
    pub fn mean(&self) -> f64 {
        self.values.iter().sum::<f64>() / self.values.len().max(1) as f64
    }
    /// The sample standard deviation (0 for one value).
    pub fn sd(&self) -> f64 {
        let n = self.values.len();
        if n < 2 {
            return 0.0;
        }
        let m = self.mean();
        let ss: f64 = self.values.iter().map(|v| (v - m) * (v - m)).sum();
        (ss / (n - 1) as f64).sqrt()
    }
    pub fn min(&self) -> f64 {
        self.values.iter().copied().fold(f64::INFINITY, f64::min)
    }
    pub fn max(&self) -> f64 {
        self.values
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max)
    }
}

/// A cell's number: `12.5`, `32 %`, `-0.4`; None for text (`T1`, `yes`, `–`).
pub fn number(cell: &str) -> Option<f64> {
    let t = cell.trim().trim_end_matches('%').trim();
    t.parse::<f64>().ok().filter(|v| v.is_finite())
}

/// How many leading columns of `table` name its rows: those before the first column with a
/// number in every row.
fn key_columns(table: &Table) -> usize {
    let numeric = |c: usize| {
        !table.rows.is_empty()
            && table
                .rows
                .iter()
                .all(|r| r.get(c).and_then(|x| number(x)).is_some())
    };
    (0..table.header.len())
        .find(|&c| numeric(c))
        .unwrap_or(table.header.len())
}

/// A cell across runs: variant, table, row, row key, column.
type CellKey = (usize, String, usize, Vec<String>, String);

/// Every numeric cell of every run, gathered by variant, table, row key and column, in the order
/// first met.
pub fn gather(runs: &[RunResult]) -> Vec<Stat> {
    let mut order: Vec<CellKey> = Vec::new();
    let mut values: BTreeMap<CellKey, Vec<(u64, f64)>> = BTreeMap::new();
    for run in runs {
        for t in &run.tables {
            let keys = key_columns(&t.table);
            for row in &t.table.rows {
                let key: Vec<String> = row.iter().take(keys).cloned().collect();
                for (c, name) in t.table.header.iter().enumerate().skip(keys) {
                    let Some(v) = row.get(c).and_then(|x| number(x)) else {
                        continue;
                    };
                    let id = (
                        run.variant,
                        t.file.clone(),
                        t.index,
                        key.clone(),
                        name.clone(),
                    );
                    let slot = values.entry(id.clone()).or_default();
                    if slot.is_empty() {
                        order.push(id);
                    }
                    slot.push((run.seed, v));
                }
            }
        }
    }
    order.sort_by(|a, b| (a.0, &a.1, a.2).cmp(&(b.0, &b.1, b.2)));
    order
        .into_iter()
        .map(|id| {
            let pairs = values.remove(&id).unwrap_or_default();
            let (variant, file, index, key, column) = id;
            Stat {
                variant,
                file,
                index,
                key,
                column,
                seeds: pairs.iter().map(|p| p.0).collect(),
                values: pairs.iter().map(|p| p.1).collect(),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(rows: &[[&str; 4]]) -> Table {
        Table {
            header: ["target", "speed", "RMS (mm)", "reduction"]
                .map(String::from)
                .to_vec(),
            rows: rows.iter().map(|r| r.map(String::from).to_vec()).collect(),
        }
    }

    fn run(variant: usize, seed: u64, rows: &[[&str; 4]]) -> RunResult {
        RunResult {
            variant,
            seed,
            tables: vec![RunTable {
                file: "table.md".into(),
                index: 0,
                table: table(rows),
            }],
        }
    }

    #[test]
    fn cells_read_as_numbers_with_percent_signs_and_text_is_not_a_number() {
        assert_eq!(number(" 12.5 "), Some(12.5));
        assert_eq!(number("32 %"), Some(32.0));
        assert_eq!(number("T1"), None);
        assert_eq!(number("–"), None);
        assert_eq!(number("NaN"), None);
    }

    #[test]
    fn the_same_row_over_seeds_gives_mean_and_sample_spread_per_column() {
        let runs = [
            run(
                0,
                1,
                &[
                    ["T1", "slow", "20.0", "30 %"],
                    ["T2", "slow", "10.0", "50 %"],
                ],
            ),
            run(
                0,
                2,
                &[
                    ["T1", "slow", "24.0", "34 %"],
                    ["T2", "slow", "12.0", "52 %"],
                ],
            ),
            run(
                1,
                1,
                &[["T1", "slow", "5.0", "80 %"], ["T2", "slow", "4.0", "82 %"]],
            ),
        ];
        let stats = gather(&runs);
        let t1 = stats
            .iter()
            .find(|s| s.variant == 0 && s.key == ["T1", "slow"] && s.column == "RMS (mm)")
            .unwrap();
        assert_eq!(t1.values, [20.0, 24.0]);
        assert_eq!(t1.seeds, [1, 2]);
        assert_eq!(t1.mean(), 22.0);
        assert!((t1.sd() - 8f64.sqrt()).abs() < 1e-12);
        assert_eq!((t1.min(), t1.max()), (20.0, 24.0));
        let other = stats
            .iter()
            .find(|s| s.variant == 1 && s.key == ["T2", "slow"] && s.column == "reduction")
            .unwrap();
        assert_eq!((other.n(), other.mean(), other.sd()), (1, 82.0, 0.0));
        assert_eq!(stats.len(), 2 * 2 + 2 * 2, "2 rows x 2 columns per variant");
        assert_eq!(stats[0].variant, 0);
    }
}
