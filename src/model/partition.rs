//! # Partitions of objects into factors
//!
//! A factorisation `C` groups the objects `0..n` into non-empty, disjoint groups that cover them
//! all. `--factors m` names the canonical partition: contiguous groups with sizes as equal as
//! possible, larger groups first (n = 4: `0,1,2,3`; `0,1/2,3`; `0,1/2/3`; `0/1/2/3`).
//! `--partition` takes any explicit one in the same notation.

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::fmt;

/// A validated partition of `0..n`.
#[derive(Debug, Clone, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(try_from = "Vec<Vec<usize>>", into = "Vec<Vec<usize>>")]
pub struct Partition {
    groups: Vec<Vec<usize>>,
    n: usize,
}

/// Refuse a list of partitions that names one twice (`--factors 1,1`): its units would share
/// coordinates, and its shards could not be merged.
pub fn check_distinct(parts: &[Partition], what: &str) -> Result<()> {
    for (i, p) in parts.iter().enumerate() {
        if parts[..i].contains(p) {
            return Err(Error::invalid(
                what,
                format!(
                    "partition {p} (|C| = {}) is given twice: allowed each at most once",
                    p.len()
                ),
            ));
        }
    }
    Ok(())
}

impl Partition {
    /// Validate explicit groups over `n` objects: every object exactly once, no empty group.
    pub fn new(groups: Vec<Vec<usize>>, n: usize) -> Result<Self> {
        let p = Self::unchecked(groups)?;
        if p.n != n {
            return Err(Error::invalid(
                "partition",
                format!("{p} covers {} objects, but the model has {n}", p.n),
            ));
        }
        Ok(p)
    }

    /// Validate groups that must cover `0..N` for the largest `N` they name.
    fn unchecked(groups: Vec<Vec<usize>>) -> Result<Self> {
        if groups.is_empty() || groups.iter().any(|g| g.is_empty()) {
            return Err(Error::invalid(
                "partition",
                "every group must hold at least one object",
            ));
        }
        let n = groups.iter().map(|g| g.len()).sum::<usize>();
        let mut seen = vec![false; n];
        for &o in groups.iter().flatten() {
            if o >= n {
                return Err(Error::invalid(
                    "partition",
                    format!("object {o} is out of range: allowed 0..={} ({n} objects listed), each exactly once", n - 1),
                ));
            }
            if seen[o] {
                return Err(Error::invalid(
                    "partition",
                    format!("object {o} appears twice; every object must appear exactly once"),
                ));
            }
            seen[o] = true;
        }
        Ok(Self { groups, n })
    }

    /// The canonical partition of `n` objects into `m` groups.
    pub fn canonical(n: usize, m: usize) -> Result<Self> {
        if n == 0 {
            return Err(Error::range("objects", n, "at least 1"));
        }
        if m == 0 || m > n {
            return Err(Error::range(
                "factors",
                m,
                format!("1..={n} (the number of objects)"),
            ));
        }
        let (base, extra) = (n / m, n % m);
        let mut groups = Vec::with_capacity(m);
        let mut next = 0;
        for g in 0..m {
            let size = base + usize::from(g < extra);
            groups.push((next..next + size).collect());
            next += size;
        }
        Self::new(groups, n)
    }

    /// Parse `"0,1/2/3"` and validate it against `n` objects.
    pub fn parse(text: &str, n: usize) -> Result<Self> {
        let listed: Vec<usize> = text
            .split(['/', ','])
            .filter_map(|t| t.trim().parse().ok())
            .collect();
        if let Some(&o) = listed.iter().find(|&&o| o >= n) {
            return Err(Error::invalid(
                "partition",
                format!(
                    "'{text}' names object {o}, but the model has {n} (objects 0..={}, each exactly once)",
                    n.saturating_sub(1)
                ),
            ));
        }
        let p = Self::parse_any(text)?;
        if p.n != n {
            let mut missing: Vec<usize> = (0..n).filter(|o| !p.contains(*o)).collect();
            missing.truncate(8);
            return Err(Error::invalid(
                "partition",
                format!(
                    "'{text}' names {} objects, but the model has {n} (objects 0..={}; missing {missing:?}), each exactly once",
                    p.n,
                    n - 1
                ),
            ));
        }
        Ok(p)
    }

    /// Parse `"0,1/2/3"` without a known object count.
    pub fn parse_any(text: &str) -> Result<Self> {
        let mut groups = Vec::new();
        for part in text.split('/') {
            let mut g = Vec::new();
            for tok in part.split(',') {
                let tok = tok.trim();
                let o: usize = tok.parse().map_err(|_| {
                    Error::invalid(
                        "partition",
                        format!("'{tok}' in '{text}' is not an object index (a whole number ≥ 0); write groups like 0,1/2/3"),
                    )
                })?;
                g.push(o);
            }
            groups.push(g);
        }
        Self::unchecked(groups)
    }

    /// The groups, in order.
    pub fn groups(&self) -> &[Vec<usize>] {
        &self.groups
    }

    /// Number of groups `|C|`.
    pub fn len(&self) -> usize {
        self.groups.len()
    }

    /// Always false: a partition has at least one group.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Number of objects.
    pub fn objects(&self) -> usize {
        self.n
    }

    fn contains(&self, o: usize) -> bool {
        self.groups.iter().any(|g| g.contains(&o))
    }

    /// A stable 64-bit key, used to seed streams independently of the order partitions are listed.
    pub fn key(&self) -> u64 {
        let mut h = 0x0B1E_C750_u64;
        for g in &self.groups {
            for &o in g {
                h = crate::rng::mix64(h ^ (o as u64 + 1));
            }
            h = crate::rng::mix64(h ^ 0xFFFF_FFFF);
        }
        h
    }
}

impl fmt::Display for Partition {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let parts: Vec<String> = self
            .groups
            .iter()
            .map(|g| {
                g.iter()
                    .map(|o| o.to_string())
                    .collect::<Vec<_>>()
                    .join(",")
            })
            .collect();
        write!(f, "{}", parts.join("/"))
    }
}

impl TryFrom<Vec<Vec<usize>>> for Partition {
    type Error = Error;
    fn try_from(groups: Vec<Vec<usize>>) -> Result<Self> {
        Self::unchecked(groups)
    }
}

impl From<Partition> for Vec<Vec<usize>> {
    fn from(p: Partition) -> Self {
        p.groups
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn canonical_partitions_of_four() {
        let s: Vec<String> = (1..=4)
            .map(|m| Partition::canonical(4, m).unwrap().to_string())
            .collect();
        assert_eq!(s, ["0,1,2,3", "0,1/2,3", "0,1/2/3", "0/1/2/3"]);
        assert_eq!(Partition::canonical(5, 2).unwrap().to_string(), "0,1,2/3,4");
    }

    #[test]
    fn rejects_bad_partitions() {
        assert!(Partition::parse("0,1/2", 4).is_err());
        assert!(Partition::parse("0,1/1/2,3", 4).is_err());
        assert!(Partition::parse("0,1/x/3", 4).is_err());
        assert!(Partition::parse("0,1//2,3", 4).is_err());
        assert!(Partition::canonical(4, 0).is_err());
        assert!(Partition::canonical(4, 5).is_err());
        assert_eq!(Partition::parse("2,0/1/3", 4).unwrap().len(), 3);
    }

    #[test]
    fn keys_distinguish_partitions() {
        let a = Partition::parse("0,1/2,3", 4).unwrap();
        let b = Partition::parse("0,2/1,3", 4).unwrap();
        assert_ne!(a.key(), b.key());
    }
}
