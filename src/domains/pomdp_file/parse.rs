//! The reader of Cassandra's `.pomdp` format: tokens with their places, the preamble, the
//! `T:`, `O:` and `R:` entries in every form the format allows, and the checks after parsing.

use super::PomdpTables;
use crate::error::{Error, Result};

/// The most table entries a file may ask for (`|A| |S|^2 |O|` for the rewards, and the
/// transitions' and observations' tables): 2^27, a gibibyte of `f64`.
pub const MAX_ENTRIES: u128 = 1 << 27;
/// The most states, actions or observations (a state is one object's value, a `u16`).
pub const MAX_COUNT: usize = 65_536;
/// How far a probability row may be from summing to 1.
pub const ROW_TOLERANCE: f64 = 1e-6;

/// A token and where it starts (1-based line and column).
#[derive(Debug, Clone)]
struct Tok {
    text: String,
    line: usize,
    col: usize,
}

/// Split the text into tokens: whitespace separates, `#` comments to the end of the line, and
/// every `:` is a token of its own.
fn tokens(text: &str) -> Vec<Tok> {
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("");
        let mut start: Option<usize> = None;
        let chars: Vec<(usize, char)> = line.char_indices().collect();
        let col_of = |byte: usize| line[..byte].chars().count() + 1;
        let flush = |start: &mut Option<usize>, end: usize, out: &mut Vec<Tok>| {
            if let Some(s) = start.take() {
                out.push(Tok {
                    text: line[s..end].to_string(),
                    line: i + 1,
                    col: col_of(s),
                });
            }
        };
        for &(b, c) in &chars {
            if c.is_whitespace() {
                flush(&mut start, b, &mut out);
            } else if c == ':' {
                flush(&mut start, b, &mut out);
                out.push(Tok {
                    text: ":".into(),
                    line: i + 1,
                    col: col_of(b),
                });
            } else if start.is_none() {
                start = Some(b);
            }
        }
        flush(&mut start, line.len(), &mut out);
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

/// One index, or `*` for all.
#[derive(Debug, Clone, Copy)]
enum Pick {
    One(usize),
    All,
}

impl Pick {
    fn range(self, n: usize) -> std::ops::Range<usize> {
        match self {
            Pick::One(i) => i..i + 1,
            Pick::All => 0..n,
        }
    }
}

/// The parser's state: the tokens, the position, and the file's name for errors.
struct Parser<'a> {
    file: &'a str,
    toks: Vec<Tok>,
    at: usize,
    end: (usize, usize),
}

impl Parser<'_> {
    fn peek(&self) -> Option<&Tok> {
        self.toks.get(self.at)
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

    fn error_at(&self, (line, col): (usize, usize), detail: String) -> Error {
        Error::invalid(format!("{}:{line}:{col}", self.file), detail)
    }

    fn next(&mut self, what: &str) -> Result<Tok> {
        let t = self.peek().cloned().ok_or_else(|| self.expected(what))?;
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

    /// A finite number (a plain decimal, no `inf` or `nan`).
    fn number(&mut self, what: &str) -> Result<f64> {
        let t = self.peek().cloned().ok_or_else(|| self.expected(what))?;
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

    /// A count (`states: 4`) or a list of names up to the next keyword.
    fn count_or_names(&mut self, what: &str) -> Result<Vec<String>> {
        let first = self.next(what)?;
        if let Ok(n) = first.text.parse::<u64>() {
            if n == 0 || n as u128 > MAX_COUNT as u128 {
                return Err(self.error_at(
                    (first.line, first.col),
                    format!("{what} = {n}: allowed 1..={MAX_COUNT}"),
                ));
            }
            return Ok((0..n).map(|i| i.to_string()).collect());
        }
        let mut names = vec![first];
        while let Some(t) = self.peek() {
            if KEYWORDS.contains(&t.text.as_str()) || t.text == ":" {
                break;
            }
            names.push(t.clone());
            self.at += 1;
        }
        if names.len() > MAX_COUNT {
            return Err(self.error_at(
                (names[0].line, names[0].col),
                format!("{} {what}: allowed at most {MAX_COUNT}", names.len()),
            ));
        }
        for (i, n) in names.iter().enumerate() {
            if n.text.parse::<u64>().is_ok() || names[..i].iter().any(|m| m.text == n.text) {
                return Err(self.error_at(
                    (n.line, n.col),
                    format!(
                        "{what} name '{}' is a number or repeats an earlier name",
                        n.text
                    ),
                ));
            }
        }
        Ok(names.into_iter().map(|t| t.text).collect())
    }

    /// An index into `names` by number or by name, or `*` where `wild`.
    fn pick(&mut self, names: &[String], what: &str, wild: bool) -> Result<Pick> {
        let want = format!(
            "{what} (0..{}{}, or a name)",
            names.len(),
            if wild { ", '*'" } else { "" }
        );
        let t = self.peek().cloned().ok_or_else(|| self.expected(&want))?;
        if wild && t.text == "*" {
            self.at += 1;
            return Ok(Pick::All);
        }
        let i = match t.text.parse::<usize>() {
            Ok(i) if i < names.len() => Some(i),
            Ok(_) => None,
            Err(_) => names.iter().position(|n| *n == t.text),
        };
        match i {
            Some(i) => {
                self.at += 1;
                Ok(Pick::One(i))
            }
            None => Err(self.expected(&want)),
        }
    }

    /// `count` numbers, or (where allowed) `uniform` or `identity`, as a row-major block.
    fn block(&mut self, count: usize, width: usize, what: &str, words: bool) -> Result<Vec<f64>> {
        if words && self.at_word("uniform") {
            self.at += 1;
            return Ok(vec![1.0 / width as f64; count]);
        }
        if words && self.at_word("identity") && count == width * width {
            self.at += 1;
            return Ok((0..count)
                .map(|k| f64::from(u8::from(k / width == k % width)))
                .collect());
        }
        (0..count).map(|_| self.number(what)).collect()
    }
}

/// Parse a `.pomdp` file's text (`file` names it in errors), then check it: every transition
/// and observation row and the start vector sum to 1 within [`ROW_TOLERANCE`].
pub fn parse(text: &str, file: &str) -> Result<PomdpTables> {
    let toks = tokens(text);
    let lines = text.lines().count().max(1);
    let last = text.lines().last().map_or(0, |l| l.chars().count());
    let mut p = Parser {
        file,
        toks,
        at: 0,
        end: (lines, last + 1),
    };
    let (mut discount, mut cost) = (None, false);
    let (mut states, mut actions, mut observations) = (None, None, None);
    let mut start_tok: Option<usize> = None;
    // The preamble, in any order, up to the first entry.
    while let Some(t) = p.peek().cloned() {
        match t.text.as_str() {
            "discount" => {
                p.at += 1;
                p.colon()?;
                let d = p.number("a discount in [0, 1)")?;
                if !(0.0..1.0).contains(&d) {
                    return Err(p.error_at(
                        (t.line, t.col),
                        format!("discount = {d}: allowed [0, 1) (the crate's planners and bounds need gamma < 1)"),
                    ));
                }
                discount = Some(d);
            }
            "values" => {
                p.at += 1;
                p.colon()?;
                cost = match p.next("'reward' or 'cost'")?.text.as_str() {
                    "reward" => false,
                    "cost" => true,
                    _ => {
                        p.at -= 1;
                        return Err(p.expected("'reward' or 'cost'"));
                    }
                };
            }
            "states" | "actions" | "observations" => {
                p.at += 1;
                p.colon()?;
                let names = p.count_or_names(&t.text)?;
                *match t.text.as_str() {
                    "states" => &mut states,
                    "actions" => &mut actions,
                    _ => &mut observations,
                } = Some(names);
            }
            "start" => {
                // Read once the states are known; remember where it is.
                start_tok = Some(p.at);
                p.at += 1;
                while let Some(u) = p.peek() {
                    if KEYWORDS.contains(&u.text.as_str()) {
                        break;
                    }
                    p.at += 1;
                }
            }
            _ => break,
        }
    }
    let head = p.at;
    let need = |x: Option<Vec<String>>, what: &str, p: &Parser| {
        x.ok_or_else(|| p.error_at((1, 1), format!("the preamble has no '{what}:' line")))
    };
    let discount = discount
        .ok_or_else(|| p.error_at((1, 1), "the preamble has no 'discount:' line".into()))?;
    let states = need(states, "states", &p)?;
    let actions = need(actions, "actions", &p)?;
    let observations = need(observations, "observations", &p)?;
    let (ns, na, no) = (states.len(), actions.len(), observations.len());
    let entries = (na as u128) * (ns as u128) * (ns as u128) * (no as u128 + 1)
        + (na as u128) * (ns as u128) * (no as u128);
    if entries > MAX_ENTRIES {
        return Err(p.error_at(
            (1, 1),
            format!(
                "{ns} states, {na} actions and {no} observations need {entries} table entries: allowed at most {MAX_ENTRIES}"
            ),
        ));
    }
    let start = match start_tok {
        None => vec![1.0 / ns as f64; ns],
        Some(at) => {
            p.at = at + 1;
            let s = start_of(&mut p, &states)?;
            p.at = head;
            s
        }
    };
    let mut t = vec![0.0; na * ns * ns];
    let mut o = vec![0.0; na * ns * no];
    let mut r = vec![0.0; na * ns * ns * no];
    while let Some(k) = p.peek().cloned() {
        p.at += 1;
        p.colon()?;
        match k.text.as_str() {
            "T" => probabilities(
                &mut p,
                &mut t,
                [
                    (&actions, ""),
                    (&states, "a start state"),
                    (&states, "an end state"),
                ],
                "a transition probability",
            )?,
            "O" => probabilities(
                &mut p,
                &mut o,
                [
                    (&actions, ""),
                    (&states, "an end state"),
                    (&observations, "an observation"),
                ],
                "an observation probability",
            )?,
            "R" => {
                let a = p.pick(&actions, "an action", true)?;
                p.colon()?;
                let s = p.pick(&states, "a start state", true)?;
                // R: a : s  then a |S| x |O| matrix; R: a : s : s' then a row of |O|.
                let (s2, z, vals) = if !p.at_colon() {
                    (
                        Pick::All,
                        Pick::All,
                        p.block(ns * no, no, "a reward", false)?,
                    )
                } else {
                    p.colon()?;
                    let s2 = p.pick(&states, "an end state", true)?;
                    if !p.at_colon() {
                        (s2, Pick::All, p.block(no, no, "a reward", false)?)
                    } else {
                        p.colon()?;
                        let z = p.pick(&observations, "an observation", true)?;
                        (s2, z, vec![p.number("a reward")?])
                    }
                };
                let sign = if cost { -1.0 } else { 1.0 };
                for a in a.range(na) {
                    for s in s.range(ns) {
                        for (i2, s2) in s2.range(ns).enumerate() {
                            for (iz, z) in z.range(no).enumerate() {
                                let v = match vals.len() {
                                    1 => vals[0],
                                    len if len == no => vals[iz],
                                    _ => vals[i2 * no + iz],
                                };
                                r[((a * ns + s) * ns + s2) * no + z] = sign * v;
                            }
                        }
                    }
                }
            }
            _ => {
                p.at -= 2;
                return Err(p.expected("'T:', 'O:' or 'R:' (or a preamble line before them)"));
            }
        }
    }
    let tables = PomdpTables {
        discount,
        states,
        actions,
        observations,
        start,
        t,
        o,
        r,
    };
    check_rows(&tables, file)?;
    Ok(tables)
}

/// A `T:` or `O:` entry into `table`, indexed `(a * n1 + x) * n2 + y` over the three name
/// lists: after the action a matrix (or `uniform`, `identity`), after `x` a row (or
/// `uniform`), after `y` one number; `*` anywhere.
fn probabilities(
    p: &mut Parser,
    table: &mut [f64],
    [(acts, _), (xs, x_what), (ys, y_what)]: [(&[String], &str); 3],
    what: &str,
) -> Result<()> {
    let (na, n1, n2) = (acts.len(), xs.len(), ys.len());
    let a = p.pick(acts, "an action", true)?;
    if !p.at_colon() {
        let m = p.block(n1 * n2, n2, what, true)?;
        for a in a.range(na) {
            table[a * n1 * n2..(a + 1) * n1 * n2].copy_from_slice(&m);
        }
        return Ok(());
    }
    p.colon()?;
    let x = p.pick(xs, x_what, true)?;
    if !p.at_colon() {
        let row = p.block(n2, n2, what, true)?;
        for a in a.range(na) {
            for x in x.range(n1) {
                let at = (a * n1 + x) * n2;
                table[at..at + n2].copy_from_slice(&row);
            }
        }
        return Ok(());
    }
    p.colon()?;
    let y = p.pick(ys, y_what, true)?;
    let v = p.number(what)?;
    for a in a.range(na) {
        for x in x.range(n1) {
            for y in y.range(n2) {
                table[(a * n1 + x) * n2 + y] = v;
            }
        }
    }
    Ok(())
}

/// The start distribution: a vector of `|S|`, `uniform`, one state, or `include:` /
/// `exclude:` and a list of states (uniform over those included, or over the rest).
fn start_of(p: &mut Parser, states: &[String]) -> Result<Vec<f64>> {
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
            while p
                .peek()
                .is_some_and(|t| !KEYWORDS.contains(&t.text.as_str()))
            {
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
                    && next.is_none_or(|t| KEYWORDS.contains(&t.text.as_str()))
            };
            if is_number && !single {
                return p.block(ns, ns, "a start probability", false);
            }
            let Pick::One(s) = p.pick(states, "a start state, 'uniform' or a vector", false)?
            else {
                unreachable!("no wildcard asked for")
            };
            listed[s] = true;
            Ok(listed.iter().map(|&l| f64::from(u8::from(l))).collect())
        }
    }
}

/// Every probability row sums to 1 within [`ROW_TOLERANCE`], and none is negative.
fn check_rows(m: &PomdpTables, file: &str) -> Result<()> {
    let (ns, na, no) = (m.states.len(), m.actions.len(), m.observations.len());
    let bad = |what: String, row: &[f64]| -> Result<()> {
        let sum: f64 = row.iter().sum();
        if let Some(x) = row.iter().find(|x| **x < 0.0) {
            return Err(Error::invalid(
                format!("{file}: {what}"),
                format!(
                    "has a negative probability {x}: allowed probabilities in [0, 1] summing to 1"
                ),
            ));
        }
        if (sum - 1.0).abs() > ROW_TOLERANCE {
            return Err(Error::invalid(
                format!("{file}: {what}"),
                format!("sums to {sum}: allowed 1 within {ROW_TOLERANCE:e}"),
            ));
        }
        Ok(())
    };
    bad("the start distribution".into(), &m.start)?;
    for a in 0..na {
        for s in 0..ns {
            bad(
                format!("T: {} : {}", m.actions[a], m.states[s]),
                &m.t[(a * ns + s) * ns..(a * ns + s + 1) * ns],
            )?;
            bad(
                format!("O: {} : {}", m.actions[a], m.states[s]),
                &m.o[(a * ns + s) * no..(a * ns + s + 1) * no],
            )?;
        }
    }
    Ok(())
}
