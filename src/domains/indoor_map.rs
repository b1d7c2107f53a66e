//! # Indoor maps for Multi-Object Search
//!
//! A map is a text grid: `#` is a wall, a letter `A`-`Z` a free cell of that room (a doorway
//! belongs to one of the rooms it joins). [`Map::parse`] checks it (rectangular, only those
//! characters, at least one free cell, every free cell reachable, at most 30,000 free cells),
//! indexes the free cells in reading order, finds each room's centre (its cell nearest to the
//! mean of its cells) and every shortest-path distance (breadth-first, 4-connected).
//! Four maps ship with the crate ([`MAPS`], `maps/*.txt`); [`Map::load`] takes one of their
//! names or a path.

use crate::error::{Error, Result};

/// The shipped maps, by name.
pub const MAPS: [(&str, &str); 4] = [
    ("office", include_str!("../../maps/office.txt")),
    ("hall", include_str!("../../maps/hall.txt")),
    ("apartment", include_str!("../../maps/apartment.txt")),
    ("wing", include_str!("../../maps/wing.txt")),
];
/// North, east, south, west, as `(dx, dy)` (`y` grows southwards).
pub const DIRS: [(i32, i32); 4] = [(0, -1), (1, 0), (0, 1), (-1, 0)];

/// A map: free cells, rooms and shortest-path distances.
#[derive(Debug, Clone)]
pub struct Map {
    /// The map's name.
    pub name: String,
    width: usize,
    height: usize,
    cells: Vec<(i32, i32)>,
    grid: Vec<Option<u16>>,
    /// The rooms' letters, and their centre cells.
    pub rooms: Vec<(char, u16)>,
    dist: Vec<u16>,
}

impl Map {
    /// Parse a map; an error names the first bad line, a disconnected map or too many cells.
    pub fn parse(name: &str, text: &str) -> Result<Map> {
        let bad = |d: String| Error::invalid(format!("map {name}"), d);
        // Blank lines are skipped, but errors name the line of the file (1-based), and widths
        // count characters, not bytes.
        let lines: Vec<(usize, &str)> = text
            .lines()
            .map(str::trim_end)
            .enumerate()
            .filter(|(_, l)| !l.is_empty())
            .collect();
        let width = lines.first().map_or(0, |(_, l)| l.chars().count());
        let (mut cells, mut grid, mut letters) = (Vec::new(), Vec::new(), Vec::new());
        for (y, &(file_line, line)) in lines.iter().enumerate() {
            let wide = line.chars().count();
            if wide != width {
                return Err(bad(format!(
                    "line {} is {wide} characters wide, not {width} as line {}",
                    file_line + 1,
                    lines[0].0 + 1
                )));
            }
            for (x, ch) in line.chars().enumerate() {
                match ch {
                    '#' => grid.push(None),
                    'A'..='Z' => {
                        grid.push(Some(cells.len() as u16));
                        cells.push((x as i32, y as i32));
                        letters.push(ch);
                    }
                    _ => {
                        return Err(bad(format!(
                            "line {} column {}: {ch:?} is neither '#' nor a room letter A-Z",
                            file_line + 1,
                            x + 1
                        )))
                    }
                }
                if cells.len() > 30_000 {
                    return Err(bad("more than 30000 free cells".into()));
                }
            }
        }
        if cells.is_empty() {
            return Err(bad("has no free cell".into()));
        }
        let mut map = Map {
            name: name.into(),
            width,
            height: lines.len(),
            cells,
            grid,
            rooms: Vec::new(),
            dist: Vec::new(),
        };
        let n = map.cells.len();
        // The distance table is n^2 u16s (1.7 GiB at 30,000 cells): checked against the memory
        // ceiling, and reserved fallibly, so a process with less memory than that (ulimit -v)
        // gets an error instead of an abort.
        let table = 2.0 * (n as f64) * (n as f64);
        crate::limits::Limits::current().memory(
            &format!("map {name}'s distance table"),
            "its free cells",
            table,
        )?;
        map.dist
            .try_reserve_exact(n * n)
            .map_err(|_| bad(format!("its distance table of {n}^2 entries could not be allocated ({:.1} GiB): the process has less memory than that", table / 1073741824.0)))?;
        map.dist.resize(n * n, u16::MAX);
        for from in 0..n {
            let mut row = vec![u16::MAX; n];
            let mut queue = std::collections::VecDeque::from([from]);
            row[from] = 0;
            while let Some(c) = queue.pop_front() {
                for d in 0..4 {
                    if let Some(e) = map.neighbour(c, d) {
                        if row[e] == u16::MAX {
                            row[e] = row[c] + 1;
                            queue.push_back(e);
                        }
                    }
                }
            }
            map.dist[from * n..(from + 1) * n].copy_from_slice(&row);
        }
        if let Some(c) = (0..n).find(|&c| map.dist[c] == u16::MAX) {
            let (x, y) = map.cells[c];
            return Err(bad(format!(
                "cell at line {} column {} cannot be reached from the first free cell",
                lines[y as usize].0 + 1,
                x + 1
            )));
        }
        let mut names: Vec<char> = letters.clone();
        names.sort_unstable();
        names.dedup();
        for r in names {
            let members: Vec<usize> = (0..n).filter(|&c| letters[c] == r).collect();
            let k = members.len() as f64;
            let mx = members.iter().map(|&c| map.cells[c].0 as f64).sum::<f64>() / k;
            let my = members.iter().map(|&c| map.cells[c].1 as f64).sum::<f64>() / k;
            let d2 = |c: &usize| {
                (map.cells[*c].0 as f64 - mx).powi(2) + (map.cells[*c].1 as f64 - my).powi(2)
            };
            let centre = *members
                .iter()
                .min_by(|a, b| d2(a).total_cmp(&d2(b)))
                .expect("a room has a cell");
            map.rooms.push((r, centre as u16));
        }
        Ok(map)
    }

    /// A shipped map by name, or a map file's path.
    pub fn load(spec: &str) -> Result<Map> {
        if let Some((name, text)) = MAPS.iter().find(|(n, _)| *n == spec) {
            return Map::parse(name, text);
        }
        let text = std::fs::read_to_string(spec).map_err(|e| {
            let names: Vec<&str> = MAPS.iter().map(|m| m.0).collect();
            Error::invalid(
                format!("map {spec}"),
                format!(
                    "is not a shipped map ({}) and cannot be read as a file: {e}",
                    names.join(", ")
                ),
            )
        })?;
        Map::parse(spec, &text)
    }

    /// Free cells.
    pub fn free_cells(&self) -> usize {
        self.cells.len()
    }
    /// `(x, y)` of a free cell.
    pub fn cell(&self, c: usize) -> (i32, i32) {
        self.cells[c]
    }
    /// The free cell at `(x, y)`, if any.
    pub fn at(&self, x: i32, y: i32) -> Option<usize> {
        let inside = (0..self.width as i32).contains(&x) && (0..self.height as i32).contains(&y);
        inside
            .then(|| self.grid[y as usize * self.width + x as usize])
            .flatten()
            .map(usize::from)
    }
    /// The free neighbour of `c` in direction `d` (north, east, south, west).
    pub fn neighbour(&self, c: usize, d: usize) -> Option<usize> {
        let (x, y) = self.cells[c];
        self.at(x + DIRS[d].0, y + DIRS[d].1)
    }
    /// Shortest-path distance between two free cells.
    pub fn distance(&self, a: usize, b: usize) -> usize {
        self.dist[a * self.cells.len() + b] as usize
    }
    /// The free cells seen from `c` facing `(dx, dy)`, sorted: within `range` (Euclidean), within
    /// 45 degrees of the direction, in line of sight; `c` itself included.
    pub fn fan_cells(&self, c: usize, (dx, dy): (i32, i32), range: i32) -> Vec<u16> {
        let (x, y) = self.cells[c];
        let mut fan = Vec::new();
        for ey in -range..=range {
            for ex in -range..=range {
                let ahead = ex * dx + ey * dy >= (ex * dy - ey * dx).abs();
                let near = ex * ex + ey * ey <= range * range;
                match self.at(x + ex, y + ey) {
                    Some(e) if near && ahead && self.visible((x, y), (x + ex, y + ey)) => {
                        fan.push(e as u16)
                    }
                    _ => {}
                }
            }
        }
        fan.sort_unstable();
        fan
    }
    /// Whether no wall lies on the straight segment between two cells (sampled every half cell).
    fn visible(&self, (x0, y0): (i32, i32), (x1, y1): (i32, i32)) -> bool {
        let steps = 2 * (x1 - x0).abs().max((y1 - y0).abs());
        (0..=steps).all(|t| {
            let f = |a: i32, b: i32| {
                (a as f64 + (b - a) as f64 * t as f64 / steps.max(1) as f64).round() as i32
            };
            self.at(f(x0, x1), f(y0, y1)).is_some()
        })
    }
}
