//! # Rock Sample's layouts and check accuracies
//!
//! The standard layouts of Silver and Veness (2010) for RS(7,8) and RS(11,11), a seeded random
//! layout for any other size, and the tables [`super::rock_sample::RockSample`] reads: the rock
//! on each cell and each check's accuracy `(1 + 2^(-d/20)) / 2` from each cell.

use crate::rng::{stream, Purpose};
use rand::RngExt;

/// The standard layouts (Silver and Veness 2010): RS(7,8) starts at (0, 3), RS(11,11) at (0, 5).
#[rustfmt::skip]
const RS78: [(u8, u8); 8] = [(2, 0), (0, 1), (3, 1), (6, 3), (2, 4), (3, 4), (5, 5), (1, 6)];
#[rustfmt::skip]
const RS1111: [(u8, u8); 11] =
    [(0, 3), (0, 7), (1, 8), (2, 4), (3, 3), (3, 8), (4, 3), (5, 8), (6, 1), (9, 3), (9, 9)];

/// The start cell and the rock cells of RS(`size`, `rocks`): the standard layout for (7, 8)
/// and (11, 11), otherwise `rocks` distinct cells other than the start, drawn from
/// `layout_seed` (the caller checks that they fit).
pub fn layout(size: usize, rocks: usize, layout_seed: u64) -> ((u8, u8), Vec<(u8, u8)>) {
    match (size, rocks) {
        (7, 8) => ((0, 3), RS78.to_vec()),
        (11, 11) => ((0, 5), RS1111.to_vec()),
        _ => {
            let start = (0u8, (size / 2) as u8);
            let key = [size as u64, rocks as u64, 0x50C5];
            let mut rng = stream(layout_seed, Purpose::Instance, &key);
            let mut cells: Vec<(u8, u8)> = Vec::new();
            while cells.len() < rocks {
                let mut draw = || rng.random_range(0..size) as u8;
                let c = (draw(), draw());
                if c != start && !cells.contains(&c) {
                    cells.push(c);
                }
            }
            (start, cells)
        }
    }
}

/// The rock on each cell (row-major), if any.
pub fn rock_index(size: usize, layout: &[(u8, u8)]) -> Vec<Option<u8>> {
    let mut rock_at = vec![None; size * size];
    for (i, &(x, y)) in layout.iter().enumerate() {
        rock_at[y as usize * size + x as usize] = Some(i as u8);
    }
    rock_at
}

/// `accuracy[cell][i]`: the probability that checking rock `i` from `cell` reads it correctly.
pub fn check_accuracy(size: usize, layout: &[(u8, u8)]) -> Vec<Vec<f64>> {
    (0..size * size)
        .map(|cell| {
            let (x, y) = ((cell % size) as f64, (cell / size) as f64);
            layout
                .iter()
                .map(|&(rx, ry)| {
                    let d = ((x - rx as f64).powi(2) + (y - ry as f64).powi(2)).sqrt();
                    (1.0 + 2f64.powf(-d / 20.0)) / 2.0
                })
                .collect()
        })
        .collect()
}
