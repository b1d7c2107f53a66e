//! The reader of Cassandra's `.pomdp` format: tokens with their places, the preamble, and the
//! `T:`, `O:` and `R:` entries in every form the format allows, read into a list of
//! [`Entry`]s that `resolve` turns into tables. Reading is linear in the file's length: tokens
//! borrow the text, names are looked up by hash, and no entry is expanded here.

use super::resolve::{self, Block, Entry, Pick, Table};
use super::PomdpTables;
use crate::error::{Error, Result};
use std::collections::HashMap;

/// The most table entries a file may ask for (`|A| |S|^2` transitions and `|A| |S| |O|`
/// observations): 2^27, a gibibyte of `f64`.
pub const MAX_ENTRIES: u128 = 1 << 27;
/// The most states, actions or observations (a state is one object's value, a `u16`).
pub const MAX_COUNT: usize = 65_536;
/// A token and where it starts (1-based line and column).
#[derive(Debug, Clone, Copy)]
pub(super) struct Tok<'a> {
    pub(super) text: &'a str,
    pub(super) line: usize,
    pub(super) col: usize,
}

/// Split the text into tokens: whitespace separates, `#` comments to the end of the line, and
/// every `:` is a token of its own. One pass; a column is counted in characters.
fn tokens(text: &str) -> Vec<Tok<'_>> {
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("");
        let mut start: Option<(usize, usize)> = None;
        let mut col = 0;
        for (b, c) in line.char_indices() {
            col += 1;
            let split = c.is_whitespace() || c == ':';
            if split {
                if let Some((s, sc)) = start.take() {
                    out.push(Tok {
                        text: &line[s..b],
                        line: i + 1,
                        col: sc,
                    });
                }
                if c == ':' {
                    out.push(Tok {
                        text: ":",
                        line: i + 1,
                        col,
                    });
                }
            } else if start.is_none() {
                start = Some((b, col));
            }
        }
        if let Some((s, sc)) = start {
            out.push(Tok {
                text: &line[s..],
                line: i + 1,
                col: sc,
            });
        }
    }
    out
}

/// The words that start a section; a name list ends at one.
const KEYWORDS: [&str; 9] = [
    "discount",
    "values",
    "states",
    "actions",
    "observations",
    "start",
    "T",
    "O",
    "R",
];

fn is_keyword(t: &Tok) -> bool {
    KEYWORDS.contains(&t.text)
}

/// A list of names (`"0"`, `"1"`, ... when the file gives a count), looked up by hash.
pub(super) struct Names {
    pub(super) list: Vec<String>,
    index: HashMap<String, usize>,
}

impl Names {
    fn counted(n: usize) -> Self {
        Self {
            list: (0..n).map(|i| i.to_string()).collect(),
            index: HashMap::new(),
        }
    }
    pub(super) fn len(&self) -> usize {
        self.list.len()
    }
    fn find(&self, word: &str) -> Option<usize> {
        match word.parse::<usize>() {
            Ok(i) if i < self.list.len() => Some(i),
            Ok(_) => None,
            Err(_) => self.index.get(word).copied(),
        }
    }
}

/// The parser's state: the tokens, the position, and the file's name for errors.
pub(super) struct Parser<'a> {
    pub(super) file: &'a str,
    toks: Vec<Tok<'a>>,
    at: usize,
    end: (usize, usize),
}

impl<'a> Parser<'a> {
    fn peek(&self) -> Option<Tok<'a>> {
        self.toks.get(self.at).copied()
    }

    /// An error at the current token (or the end of the file): `FILE:LINE:COL: expected X,
    /// found 'Y'`.
    fn expected(&self, what: &str) -> Error {
        let (place, found) = match self.peek() {
            Some(t) => ((t.line, t.col), format!("'{}'", t.text)),
            None => (self.end, "the end of the file".to_string()),
        };
        self.error_at(place, format!("expected {what}, found {found}"))
    }

    pub(super) fn error_at(&self, (line, col): (usize, usize), detail: String) -> Error {
        Error::invalid(format!("{}:{line}:{col}", self.file), detail)
    }

    fn next(&mut self, what: &str) -> Result<Tok<'a>> {
        let t = self.peek().ok_or_else(|| self.expected(what))?;
        self.at += 1;
        Ok(t)
    }

    fn colon(&mut self) -> Result<()> {
        match self.peek() {
            Some(t) if t.text == ":" => {
                self.at += 1;
                Ok(())
            }
            _ => Err(self.expected("':'")),
        }
    }

    fn at_colon(&self) -> bool {
        self.peek().is_some_and(|t| t.text == ":")
    }

    fn at_word(&self, w: &str) -> bool {
        self.peek().is_some_and(|t| t.text == w)
    }

    /// At a keyword or the end of the file: where a section ends.
    fn at_section_end(&self) -> bool {
        self.peek().is_none_or(|t| is_keyword(&t))
    }

    /// A finite number (a plain decimal, no `inf` or `nan`).
    fn number(&mut self, what: &str) -> Result<f64> {
        let t = self.peek().ok_or_else(|| self.expected(what))?;
        let plain = !t.text.is_empty()
            && t.text
                .chars()
                .all(|c| c.is_ascii_digit() || "+-.eE".contains(c))
            && t.text.chars().any(|c| c.is_ascii_digit());
        match t.text.parse::<f64>() {
            Ok(x) if plain && x.is_finite() => {
                self.at += 1;
                Ok(x)
            }
            _ => Err(self.expected(what)),
        }
    }

    /// A count (`states: 4`) or a list of names up to the next keyword or `:`.
    fn count_or_names(&mut self, what: &str) -> Result<Names> {
        let first = self.next(what)?;
        if let Ok(n) = first.text.parse::<u64>() {
            if n == 0 || n as u128 > MAX_COUNT as u128 {
                return Err(self.error_at(
                    (first.line, first.col),
                    format!("{what} = {n}: allowed 1..={MAX_COUNT}"),
                ));
            }
            return Ok(Names::counted(n as usize));
        }
        let mut names = vec![first];
        while let Some(t) = self.peek() {
            if is_keyword(&t) || t.text == ":" {
                break;
            }
            names.push(t);
            self.at += 1;
        }
        if names.len() > MAX_COUNT {
            return Err(self.error_at(
                (names[0].line, names[0].col),
                format!("{} {what}: allowed at most {MAX_COUNT}", names.len()),
            ));
        }
        let mut index = HashMap::with_capacity(names.len());
        for (i, n) in names.iter().enumerate() {
            if n.text.parse::<u64>().is_ok() || index.insert(n.text.to_string(), i).is_some() {
                return Err(self.error_at(
                    (n.line, n.col),
                    format!(
                        "{what} name '{}' is a number or repeats an earlier name",
                        n.text
                    ),
                ));
            }
        }
        Ok(Names {
            list: names.into_iter().map(|t| t.text.to_string()).collect(),
            index,
        })
    }

    /// An index into `names` by number or by name, or `*` where `wild`.
    fn pick(&mut self, names: &Names, what: &str, wild: bool) -> Result<Pick> {
        let t = self.peek();
        if wild && t.is_some_and(|t| t.text == "*") {
            self.at += 1;
            return Ok(Pick::All);
        }
        match t.and_then(|t| names.find(t.text)) {
            Some(i) => {
                self.at += 1;
                Ok(Pick::One(i))
            }
            None => Err(self.expected(&format!(
                "{what} (0..{}{}, or a name)",
                names.len(),
                if wild { ", '*'" } else { "" }
            ))),
        }
    }

    /// `count` numbers, or (where allowed) one of `words`, as a block of a row or matrix.
    fn block(&mut self, count: usize, what: &str, words: &[&str]) -> Result<Block> {
        for w in words {
            if self.at_word(w) {
                self.at += 1;
                return Ok(match *w {
                    "uniform" => Block::Uniform,
                    "identity" => Block::Identity,
                    _ => Block::Reset,
                });
            }
        }
        let values = (0..count)
            .map(|_| self.number(what))
            .collect::<Result<Vec<_>>>()?;
        Ok(Block::Values(values))
    }
}

/// Parse a `.pomdp` file's text (`file` names it in errors), then check it: every transition
/// and observation row and the start vector sum to 1 within [`super::ROW_TOLERANCE`] (and are then
/// divided by their sums). The memory the tables need and the work their entries ask for are
/// checked against the ceilings in force before either is spent.
pub fn parse(text: &str, file: &str) -> Result<PomdpTables> {
    // A token is three words; the text's length bounds their count.
    crate::limits::Limits::current().memory(
        &format!("reading {file}"),
        "the file's length",
        text.len() as f64 * 16.0,
    )?;
    let lines = text.lines().count().max(1);
    let last = text.lines().last().map_or(0, |l| l.chars().count());
    let mut p = Parser {
        file,
        toks: tokens(text),
        at: 0,
        end: (lines, last + 1),
    };
    let (mut discount, mut cost) = (None, false);
    let (mut states, mut actions, mut observations) = (None, None, None);
    let mut start_at: Option<(usize, usize)> = None;
    // The preamble, in any order, up to the first entry.
    while let Some(t) = p.peek() {
        match t.text {
            "discount" => {
                p.at += 1;
                p.colon()?;
                let d = p.number("a discount in [0, 1]")?;
                if !(0.0..=1.0).contains(&d) {
                    return Err(
                        p.error_at((t.line, t.col), format!("discount = {d}: allowed [0, 1]"))
                    );
                }
                discount = Some(d);
            }
            "values" => {
                p.at += 1;
                p.colon()?;
                cost = match p.peek().map(|t| t.text) {
                    Some("reward") => false,
                    Some("cost") => true,
                    _ => return Err(p.expected("'reward' or 'cost'")),
                };
                p.at += 1;
            }
            "states" | "actions" | "observations" => {
                p.at += 1;
                p.colon()?;
                let names = p.count_or_names(t.text)?;
                *match t.text {
                    "states" => &mut states,
                    "actions" => &mut actions,
                    _ => &mut observations,
                } = Some(names);
            }
            "start" => {
                // Read once the states are known; remember where it is and where it ends.
                let from = p.at + 1;
                p.at += 1;
                while !p.at_section_end() {
                    p.at += 1;
                }
                start_at = Some((from, p.at));
            }
            _ => break,
        }
    }
    let head = p.at;
    let need = |x: Option<Names>, what: &str, p: &Parser| {
        x.ok_or_else(|| p.error_at((1, 1), format!("the preamble has no '{what}:' line")))
    };
    let discount = discount
        .ok_or_else(|| p.error_at((1, 1), "the preamble has no 'discount:' line".into()))?;
    let states = need(states, "states", &p)?;
    let actions = need(actions, "actions", &p)?;
    let observations = need(observations, "observations", &p)?;
    let (ns, na, no) = (states.len(), actions.len(), observations.len());
    let entries = (na as u128) * (ns as u128) * (ns as u128 + no as u128);
    if entries > MAX_ENTRIES {
        return Err(p.error_at(
            (1, 1),
            format!(
                "{ns} states, {na} actions and {no} observations need {entries} table entries: allowed at most {MAX_ENTRIES}"
            ),
        ));
    }
    resolve::check_memory(file, ns, na, no)?;
    let start = match start_at {
        None => vec![1.0 / ns as f64; ns],
        Some((from, to)) => {
            p.at = from;
            let s = start_of(&mut p, &states)?;
            if p.at != to {
                return Err(p.expected("the end of the start distribution (a keyword)"));
            }
            p.at = head;
            s
        }
    };
    let mut list = Vec::new();
    while let Some(k) = p.peek() {
        let table = match k.text {
            "T" => Table::T,
            "O" => Table::O,
            "R" => Table::R,
            _ => return Err(p.expected("'T:', 'O:' or 'R:' (or a preamble line before them)")),
        };
        p.at += 1;
        p.colon()?;
        list.push(match table {
            Table::R => reward(&mut p, &actions, &states, &observations)?,
            _ => probabilities(&mut p, table, &actions, &states, &observations)?,
        });
    }
    let sign = if cost { -1.0 } else { 1.0 };
    resolve::tables(
        file,
        discount,
        [states.list, actions.list, observations.list],
        start,
        &list,
        sign,
    )
}

/// A `T:` or `O:` entry: after the action a matrix (or `uniform`, `identity`), after the row's
/// state a row (or `uniform`, and for `T:` `reset`, the start distribution), after the column
/// one number; `*` anywhere.
fn probabilities(
    p: &mut Parser,
    table: Table,
    acts: &Names,
    states: &Names,
    obs: &Names,
) -> Result<Entry> {
    let (x_what, ys, y_what, what) = match table {
        Table::T => (
            "a start state",
            states,
            "an end state",
            "a transition probability",
        ),
        _ => (
            "an end state",
            obs,
            "an observation",
            "an observation probability",
        ),
    };
    let (n1, n2) = (states.len(), ys.len());
    let a = p.pick(acts, "an action", true)?;
    if !p.at_colon() {
        let words: &[&str] = if n1 == n2 {
            &["uniform", "identity"]
        } else {
            &["uniform"]
        };
        let block = p.block(n1 * n2, what, words)?;
        return Ok(Entry::new(
            table,
            a,
            Pick::All,
            [Pick::All, Pick::All],
            block,
        ));
    }
    p.colon()?;
    let x = p.pick(states, x_what, true)?;
    if !p.at_colon() {
        let words: &[&str] = match table {
            Table::T => &["uniform", "reset"],
            _ => &["uniform"],
        };
        let block = p.block(n2, what, words)?;
        return Ok(Entry::new(table, a, x, [Pick::All, Pick::All], block));
    }
    p.colon()?;
    let y = p.pick(ys, y_what, true)?;
    let v = p.number(what)?;
    Ok(Entry::new(table, a, x, [y, Pick::All], Block::One(v)))
}

/// An `R:` entry: after the start state an `|S| x |O|` matrix, after the end state a row of
/// `|O|`, after the observation one number.
fn reward(p: &mut Parser, acts: &Names, states: &Names, obs: &Names) -> Result<Entry> {
    let (ns, no) = (states.len(), obs.len());
    let a = p.pick(acts, "an action", true)?;
    p.colon()?;
    let s = p.pick(states, "a start state", true)?;
    if !p.at_colon() {
        let block = p.block(ns * no, "a reward", &[])?;
        return Ok(Entry::new(Table::R, a, s, [Pick::All, Pick::All], block));
    }
    p.colon()?;
    let s2 = p.pick(states, "an end state", true)?;
    if !p.at_colon() {
        let block = p.block(no, "a reward", &[])?;
        return Ok(Entry::new(Table::R, a, s, [s2, Pick::All], block));
    }
    p.colon()?;
    let z = p.pick(obs, "an observation", true)?;
    let v = p.number("a reward")?;
    Ok(Entry::new(Table::R, a, s, [s2, z], Block::One(v)))
}

/// The start distribution: a vector of `|S|`, `uniform`, one state, or `include:` /
/// `exclude:` and a list of states (uniform over those included, or over the rest).
fn start_of(p: &mut Parser, states: &Names) -> Result<Vec<f64>> {
    let ns = states.len();
    let mode = if p.at_word("include") || p.at_word("exclude") {
        let w = p.next("include or exclude")?.text;
        Some(w == "include")
    } else {
        None
    };
    p.colon()?;
    let mut listed = vec![false; ns];
    match mode {
        Some(include) => {
            while !p.at_section_end() {
                if let Pick::One(s) = p.pick(states, "a state", false)? {
                    listed[s] = true;
                }
            }
            let chosen: Vec<bool> = listed.iter().map(|&l| l == include).collect();
            let k = chosen.iter().filter(|&&c| c).count();
            if k == 0 {
                return Err(p.expected("a start set that leaves at least one state"));
            }
            Ok(chosen
                .iter()
                .map(|&c| if c { 1.0 / k as f64 } else { 0.0 })
                .collect())
        }
        None if p.at_word("uniform") => {
            p.at += 1;
            Ok(vec![1.0 / ns as f64; ns])
        }
        None => {
            let is_number = p.peek().is_some_and(|t| t.text.parse::<f64>().is_ok());
            let single = ns > 1 && is_number && {
                // One state by index: a lone integer followed by a keyword or the end.
                let next = p.toks.get(p.at + 1);
                p.peek().is_some_and(|t| t.text.parse::<usize>().is_ok())
                    && next.is_none_or(is_keyword)
            };
            if is_number && !single {
                return (0..ns).map(|_| p.number("a start probability")).collect();
            }
            if let Pick::One(s) = p.pick(states, "a start state, 'uniform' or a vector", false)? {
                listed[s] = true;
            }
            Ok(listed.iter().map(|&l| f64::from(u8::from(l))).collect())
        }
    }
}
