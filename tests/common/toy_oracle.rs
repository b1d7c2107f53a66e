//! The joint model of the toy written directly from spec 01's formulas, state by state and
//! observation by observation: an oracle that the derived models are held to.
#![allow(dead_code)]

use rademacher::domains::line_sense::{CellState, FactorModel, LineSense, LEFT, RIGHT};
use rademacher::model::object::ObjectDomain;
use rademacher::model::{ActionId, Explicit, Pomdp, RewardNoise};
use std::sync::Arc;

/// The joint (ground) model, written directly from spec 01's formulas, state by state and
/// observation by observation. It is slow and exists as an oracle: [`FactorModel`] with one
/// group must agree with it exactly.
#[derive(Debug, Clone)]
pub struct OracleJoint {
    inst: Arc<LineSense>,
}

impl OracleJoint {
    /// The joint model of an instance.
    pub fn new(inst: Arc<LineSense>) -> Self {
        Self { inst }
    }
}

impl Pomdp for OracleJoint {
    type State = CellState;
    type Obs = u16;
    fn num_actions(&self) -> usize {
        2 + self.inst.objects
    }
    fn discount(&self) -> f64 {
        self.inst.gamma
    }
}

impl Explicit for OracleJoint {
    fn expected_reward(&self, s: &CellState, a: ActionId) -> f64 {
        let p2 = match a {
            LEFT => (*s.known() as usize).saturating_sub(1),
            RIGHT => ((*s.known() as usize) + 1).min(self.inst.locations - 1),
            _ => *s.known() as usize,
        };
        let count = s.values().iter().filter(|&&x| x as usize == p2).count();
        self.inst.r_s[p2] + self.inst.r_o[p2][count]
    }

    fn transitions(&self, s: &CellState, a: ActionId, out: &mut Vec<(CellState, f64)>) {
        out.clear();
        let p2 = match a {
            LEFT => (*s.known() as usize).saturating_sub(1),
            RIGHT => ((*s.known() as usize) + 1).min(self.inst.locations - 1),
            _ => *s.known() as usize,
        };
        out.push((s.with_known(p2 as u8), 1.0));
    }

    fn observations(&self, a: ActionId, next: &CellState, out: &mut Vec<(u16, f64)>) {
        out.clear();
        if a < 2 {
            out.push((0, 1.0));
            return;
        }
        let t = a - 2;
        let n = self.inst.objects;
        let rho = self.inst.rho;
        let e: Vec<bool> = (next.values().iter())
            .map(|&x| x == u16::from(*next.known()))
            .collect();
        for z in 0..(1u32 << n) {
            let bit = |j: usize| (z >> j) & 1 == 1;
            if bit(t) != e[t] {
                continue;
            }
            let mut p = 1.0;
            for j in (0..n).filter(|&j| j != t) {
                let own = if bit(j) == e[j] { 1.0 - rho } else { 0.0 };
                let copy = if bit(j) == bit(t) { rho } else { 0.0 };
                p *= own + copy;
            }
            if p > 0.0 {
                out.push((z as u16, p));
            }
        }
    }

    fn observation_space(&self, a: ActionId) -> Vec<u16> {
        let count = if a < 2 { 1 } else { 1u32 << self.inst.objects };
        (0..count).map(|z| z as u16).collect()
    }

    fn initial_distribution(&self, out: &mut Vec<(CellState, f64)>) {
        FactorModel::joint(self.inst.clone()).initial_distribution(out);
    }

    fn reward_bounds(&self) -> (f64, f64) {
        let all: Vec<usize> = (0..self.inst.objects).collect();
        ObjectDomain::reward_bounds(&*self.inst, &all, 1)
    }
    fn reward_noise(&self) -> Option<RewardNoise> {
        ObjectDomain::reward_noise(&*self.inst)
    }
}
