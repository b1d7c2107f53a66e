//! From a file's list of entries to its tables, with the cost known before it is spent.
//!
//! Later entries overwrite earlier ones, so an entry that covers a whole row makes every
//! earlier entry on that row dead: each row starts from the last entry that covers it whole,
//! and nothing before it is expanded. A first pass finds those entries and counts the cells
//! the live ones write; that count, and the memory of the reward rows that vary with the next
//! state or the reading, are checked against the ceilings in force before any is written.
//! Rewards are kept per `(a, s)`: a constant row as its value, any other row as an `|S| x |O|`
//! block only until its expectation `sum_{s', o} T O R` is taken.

use super::PomdpTables;
use crate::error::{Error, Result};
use crate::limits::{Limits, SPEED_MARGIN};

/// How far a probability row may be from summing to 1: 1e-5, the tolerance of pomdp-solve's
/// and SARSOP's readers (`EPSILON` in their `pomdp_spec.y`). A row within it is then divided by
/// its sum, so that every row the crate uses sums to 1 to rounding.
pub const ROW_TOLERANCE: f64 = 1e-5;

/// One index, or `*` for all.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Pick {
    One(usize),
    All,
}

impl Pick {
    pub(super) fn range(self, n: usize) -> std::ops::Range<usize> {
        match self {
            Pick::One(i) => i..i + 1,
            Pick::All => 0..n,
        }
    }
    pub(super) fn len(self, n: usize) -> usize {
        match self {
            Pick::One(_) => 1,
            Pick::All => n,
        }
    }
}

/// Which table an entry writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Table {
    /// `T(s' | s, a)`: rows `(a, s)`, columns `s'`.
    T,
    /// `O(o | s', a)`: rows `(a, s')`, columns `o`.
    O,
    /// `R(a, s, s', o)`: rows `(a, s)`, columns `(s', o)`.
    R,
}

/// An entry's numbers, as the file gives them.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Block {
    /// One number for every cell the entry covers.
    One(f64),
    /// A row (the same for every row the entry covers) or a matrix (one row per row).
    Values(Vec<f64>),
    /// `uniform`: `1/width` in every cell.
    Uniform,
    /// `identity`: 1 where the column is the row.
    Identity,
    /// `reset`: the start distribution.
    Reset,
}

/// One `T:`, `O:` or `R:` entry: the rows `a x x` it covers, the columns in them (`cols`:
/// the end state and, for `R:`, the observation), and its numbers.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Entry {
    table: Table,
    a: Pick,
    x: Pick,
    cols: [Pick; 2],
    block: Block,
}

impl Entry {
    pub(super) fn new(table: Table, a: Pick, x: Pick, cols: [Pick; 2], block: Block) -> Self {
        Self {
            table,
            a,
            x,
            cols,
            block,
        }
    }

    /// Whether it writes every cell of each row it covers.
    fn whole_row(&self) -> bool {
        match self.block {
            Block::One(_) => self.cols == [Pick::All, Pick::All],
            _ => self.table != Table::R || self.cols[0] == Pick::All,
        }
    }

    /// The rows it covers, as `(a, x)` pairs.
    fn rows(&self, na: usize, nx: usize) -> impl Iterator<Item = (usize, usize)> {
        let xs = self.x.range(nx);
        self.a
            .range(na)
            .flat_map(move |a| xs.clone().map(move |x| (a, x)))
    }

    fn row_count(&self, na: usize, nx: usize) -> u128 {
        self.a.len(na) as u128 * self.x.len(nx) as u128
    }

    /// Cells written per row covered, in a row of `width` (`R:`: `ns` end states by `no`
    /// observations).
    fn cells(&self, width: usize, ns: usize, no: usize) -> u128 {
        match (self.table, &self.block) {
            (Table::R, Block::One(_)) if self.whole_row() => 1,
            (Table::R, Block::One(_)) => {
                self.cols[0].len(ns) as u128 * self.cols[1].len(no) as u128
            }
            (Table::R, _) => self.cols[0].len(ns) as u128 * no as u128,
            (_, Block::One(_)) => self.cols[0].len(width) as u128,
            _ => width as u128,
        }
    }

    /// Write its cells of row `x` into `row` (of `width` columns; `R:` rows are `s' * no + o`).
    fn fill(&self, x: usize, row: &mut [f64], start: &[f64], no: usize) {
        let width = row.len();
        match (&self.block, self.table) {
            (Block::One(v), Table::R) => {
                for s2 in self.cols[0].range(width / no) {
                    for o in self.cols[1].range(no) {
                        row[s2 * no + o] = *v;
                    }
                }
            }
            (Block::One(v), _) => self.cols[0].range(width).for_each(|y| row[y] = *v),
            (Block::Uniform, _) => row.fill(1.0 / width as f64),
            (Block::Identity, _) => {
                row.fill(0.0);
                row[x] = 1.0;
            }
            (Block::Reset, _) => row.copy_from_slice(start),
            (Block::Values(v), Table::R) if v.len() == no && width != no => {
                for s2 in self.cols[0].range(width / no) {
                    row[s2 * no..(s2 + 1) * no].copy_from_slice(v);
                }
            }
            (Block::Values(v), _) if v.len() == width => row.copy_from_slice(v),
            (Block::Values(v), _) => row.copy_from_slice(&v[x * width..(x + 1) * width]),
        }
    }
}

/// Cells written a second on the development machine (a fill or a copy): measured about
/// 4e8; taken low so that the refusal is only of what is far out of reach.
const CELLS_PER_SECOND: f64 = 2e8;

/// Refuse tables for `ns` states, `na` actions and `no` observations that the memory ceiling
/// cannot hold: `T`, `O` and the expected rewards, 8 bytes a cell.
pub(super) fn check_memory(file: &str, ns: usize, na: usize, no: usize) -> Result<()> {
    let cells = na as f64 * ns as f64 * (ns as f64 + no as f64 + 1.0);
    Limits::current().memory(
        &format!("the tables of {file}"),
        "its states, actions and observations",
        8.0 * cells,
    )
}

/// One table's rows, and for each the index of the last entry that covers it whole (or 0):
/// entries before that are dead on the row.
struct Rows {
    table: Table,
    na: usize,
    nx: usize,
    width: usize,
    first: Vec<usize>,
}

impl Rows {
    fn new(table: Table, entries: &[(usize, &Entry)], na: usize, ns: usize, no: usize) -> Self {
        let width = match table {
            Table::T => ns,
            Table::O => no,
            Table::R => ns * no,
        };
        let mut first = vec![0; na * ns];
        for &(i, e) in entries {
            if e.whole_row() {
                for (a, x) in e.rows(na, ns) {
                    first[a * ns + x] = i;
                }
            }
        }
        Self {
            table,
            na,
            nx: ns,
            width,
            first,
        }
    }

    fn live(&self, i: usize, a: usize, x: usize) -> bool {
        i >= self.first[a * self.nx + x]
    }
}

/// The entries of `table` still live somewhere, with their indices in the file: those from the
/// last one that covers every row whole (all `*`), if there is one.
fn live_entries(list: &[Entry], table: Table) -> Vec<(usize, &Entry)> {
    let of: Vec<(usize, &Entry)> = list
        .iter()
        .enumerate()
        .filter(|(_, e)| e.table == table)
        .collect();
    let from = of
        .iter()
        .rposition(|(_, e)| e.whole_row() && e.a == Pick::All && e.x == Pick::All)
        .unwrap_or(0);
    of[from..].to_vec()
}

/// The tables of a parsed file: `names` are the states, actions and observations, `sign` is
/// -1 for costs. Rows are checked, then normalised (module docs of [`super::parse`]).
pub(super) fn tables(
    file: &str,
    discount: f64,
    names: [Vec<String>; 3],
    start: Vec<f64>,
    list: &[Entry],
    sign: f64,
) -> Result<PomdpTables> {
    let [states, actions, observations] = names;
    let (ns, na, no) = (states.len(), actions.len(), observations.len());
    let live = [Table::T, Table::O, Table::R].map(|t| live_entries(list, t));
    // The first pass visits each live entry's rows; its own cost is checked first.
    let visits: u128 = live
        .iter()
        .flatten()
        .map(|(_, e)| e.row_count(na, ns))
        .sum();
    let limits = Limits::current();
    let what = format!("reading the entries of {file}");
    let param = "its T:, O: and R: entries";
    limits.time(
        &what,
        param,
        visits as f64 / CELLS_PER_SECOND / SPEED_MARGIN,
    )?;
    let rows = [Table::T, Table::O, Table::R].map(|t| Rows::new(t, &live[t as usize], na, ns, no));
    let mut cells: u128 = 0;
    let mut dense = vec![false; na * ns];
    for (t, r) in live.iter().zip(&rows) {
        for &(i, e) in t {
            let per = e.cells(r.width, ns, no);
            for (a, x) in e.rows(na, ns) {
                if r.live(i, a, x) {
                    cells += per;
                    if r.table == Table::R && !matches!(e.block, Block::One(_) if e.whole_row()) {
                        dense[a * ns + x] = true;
                    }
                }
            }
        }
    }
    let dense_rows = dense.iter().filter(|&&d| d).count() as f64;
    // A varying reward row is filled and then summed against T and O: twice its cells.
    cells += 2 * dense_rows as u128 * (ns * no) as u128;
    limits.time(&what, param, cells as f64 / CELLS_PER_SECOND / SPEED_MARGIN)?;
    limits.memory(&what, param, 8.0 * dense_rows * (ns * no) as f64)?;

    let mut t = vec![0.0; na * ns * ns];
    let mut o = vec![0.0; na * ns * no];
    for (table, out) in [(Table::T, &mut t), (Table::O, &mut o)] {
        let r = &rows[table as usize];
        for &(i, e) in &live[table as usize] {
            for (a, x) in e.rows(r.na, r.nx) {
                if r.live(i, a, x) {
                    let at = (a * r.nx + x) * r.width;
                    e.fill(x, &mut out[at..at + r.width], &start, no);
                }
            }
        }
    }
    let mut tables = PomdpTables {
        discount,
        states,
        actions,
        observations,
        start,
        t,
        o,
        reward: vec![0.0; na * ns],
    };
    check_rows(&mut tables, file)?;
    tables.reward = rewards(
        &tables,
        &rows[Table::R as usize],
        &live[Table::R as usize],
        sign,
    );
    Ok(tables)
}

/// `E[R | s, a]` per `(a, s)`: each row from its live entries, a constant row as its value and
/// any other as its expectation under the (checked) `T` and `O`.
fn rewards(m: &PomdpTables, r: &Rows, live: &[(usize, &Entry)], sign: f64) -> Vec<f64> {
    let (ns, na, no) = m.sizes();
    let mut base = vec![0.0; na * ns];
    let mut block: Vec<Option<Vec<f64>>> = vec![None; na * ns];
    for &(i, e) in live {
        for (a, s) in e.rows(na, ns) {
            if !r.live(i, a, s) {
                continue;
            }
            let k = a * ns + s;
            match e.block {
                Block::One(v) if e.whole_row() => {
                    base[k] = v;
                    block[k] = None;
                }
                _ => {
                    let row = block[k].get_or_insert_with(|| vec![base[k]; ns * no]);
                    e.fill(s, row, &m.start, no);
                }
            }
        }
    }
    (0..na * ns)
        .map(|k| {
            let (a, s) = (k / ns, k % ns);
            let e = match &block[k] {
                None => base[k],
                Some(row) => (0..ns)
                    .map(|s2| {
                        let p = m.transition(a, s, s2);
                        if p == 0.0 {
                            return 0.0;
                        }
                        let obs = &m.o[(a * ns + s2) * no..(a * ns + s2 + 1) * no];
                        let rs = &row[s2 * no..(s2 + 1) * no];
                        p * obs.iter().zip(rs).map(|(q, r)| q * r).sum::<f64>()
                    })
                    .sum(),
            };
            sign * e
        })
        .collect()
}

/// Every probability row sums to 1 within [`ROW_TOLERANCE`] and none is negative; one that
/// is off by more than rounding (1e-12) is then divided by its sum.
fn check_rows(m: &mut PomdpTables, file: &str) -> Result<()> {
    let (ns, _, no) = m.sizes();
    let check = |what: &dyn Fn() -> String, row: &mut [f64]| -> Result<()> {
        if let Some(x) = row.iter().find(|x| **x < 0.0) {
            return Err(Error::invalid(
                format!("{file}: {}", what()),
                format!(
                    "has a negative probability {x}: allowed probabilities in [0, 1] summing to 1"
                ),
            ));
        }
        let sum: f64 = row.iter().sum();
        if (sum - 1.0).abs() > ROW_TOLERANCE {
            return Err(Error::invalid(
                format!("{file}: {}", what()),
                format!(
                    "sums to {sum:.9} ({:+.3e} from 1): allowed 1 within {ROW_TOLERANCE:e}, the tolerance of pomdp-solve and SARSOP",
                    sum - 1.0
                ),
            ));
        }
        // Only a row off by more than rounding is rescaled, so that a file written by the
        // crate reads back to the same numbers.
        if (sum - 1.0).abs() > 1e-12 {
            row.iter_mut().for_each(|x| *x /= sum);
        }
        Ok(())
    };
    check(&|| "the start distribution".into(), &mut m.start)?;
    let (actions, states) = (&m.actions, &m.states);
    for (a, an) in actions.iter().enumerate() {
        for (s, sn) in states.iter().enumerate() {
            check(
                &|| format!("T: {an} : {sn}"),
                &mut m.t[(a * ns + s) * ns..(a * ns + s + 1) * ns],
            )?;
            check(
                &|| format!("O: {an} : {sn}"),
                &mut m.o[(a * ns + s) * no..(a * ns + s + 1) * no],
            )?;
        }
    }
    Ok(())
}
