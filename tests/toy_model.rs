//! The toy domain: the derived factor, product and joint models against spec 01's formulas
//! (the oracle in `common/toy_oracle.rs`), the model checker, abstraction and instance files.

mod common;

use common::toy_oracle::OracleJoint;
use rademacher::domains::line_sense::{
    cell_state, sense, CellState, FactorModel, GenParams, LineSense, FAR,
};
use rademacher::model::check::{check_model, CheckConfig};
use rademacher::model::partition::Partition;
use rademacher::model::{ActionId, Explicit, Factored, Generative, Pomdp, Step};
use rademacher::rng::{stream, Purpose};
use rand::Rng;
use std::sync::Arc;

fn instance(n: usize, l: usize, seed: u64) -> Arc<LineSense> {
    let p = GenParams {
        objects: n,
        locations: l,
        ..GenParams::default()
    };
    Arc::new(LineSense::generate(&p, &mut stream(seed, Purpose::Instance, &[0])).unwrap())
}

fn all_states(model: &impl Explicit<State = CellState>) -> Vec<CellState> {
    let mut init = Vec::new();
    model.initial_distribution(&mut init);
    init.into_iter().map(|(s, _)| s).collect()
}

#[test]
fn one_group_reproduces_the_joint_model() {
    for seed in 0..3 {
        let inst = instance(3, 5, seed);
        let joint = OracleJoint::new(inst.clone());
        let fm = inst.factored(&Partition::canonical(3, 1).unwrap()).unwrap();
        let factor = &fm.factors()[0];
        let (mut t1, mut t2, mut o1, mut o2) = (vec![], vec![], vec![], vec![]);
        for base in all_states(factor) {
            for p in 0..inst.locations {
                let cells: Vec<usize> = base.values().iter().map(|&x| x as usize).collect();
                let s = cell_state(p, &cells);
                for a in 0..factor.num_actions() {
                    assert_eq!(factor.expected_reward(&s, a), joint.expected_reward(&s, a));
                    factor.transitions(&s, a, &mut t1);
                    joint.transitions(&s, a, &mut t2);
                    assert_eq!(t1, t2);
                    factor.observations(a, &t1[0].0, &mut o1);
                    joint.observations(a, &t1[0].0, &mut o2);
                    o1.sort_by_key(|x| x.0);
                    assert_eq!(o1.len(), o2.len(), "state {s:?} action {a}");
                    for (x, y) in o1.iter().zip(&o2) {
                        assert_eq!(x.0, y.0);
                        assert!((x.1 - y.1).abs() < 1e-12);
                    }
                }
            }
        }
        assert_eq!(factor.reward_bounds(), joint.reward_bounds());
    }
}

/// Outside-factor sensing against the formula `1/2 sum_c prod_j ((1-rho)[z_j=e_j] + rho[z_j=c])`.
#[test]
fn outside_sense_matches_the_coin_formula() {
    let inst = instance(4, 4, 9);
    let fm = inst
        .factored(&Partition::parse("0,1,2/3", 4).unwrap())
        .unwrap();
    let f = &fm.factors()[0];
    let rho = inst.rho;
    let mut out = vec![];
    for s in all_states(f) {
        f.observations(sense(3), &s, &mut out);
        let e: Vec<bool> = (s.values().iter())
            .map(|&x| x == u16::from(*s.known()))
            .collect();
        let total: f64 = out.iter().map(|x| x.1).sum();
        assert!((total - 1.0).abs() < 1e-12);
        for z in 0..8u16 {
            let mut p = 0.0;
            for c in [false, true] {
                let mut q = 0.5;
                for (j, &ej) in e.iter().enumerate() {
                    let zj = (z >> j) & 1 == 1;
                    q *= (if zj == ej { 1.0 - rho } else { 0.0 })
                        + (if zj == c { rho } else { 0.0 });
                }
                p += q;
            }
            let got = out.iter().find(|x| x.0 == z).map_or(0.0, |x| x.1);
            assert!((got - p).abs() < 1e-12, "z={z} state {s:?}");
        }
    }
}

#[test]
fn every_factorisation_passes_the_model_checker() {
    let inst = instance(4, 6, 3);
    for m in 1..=4 {
        let fm = inst.factored(&Partition::canonical(4, m).unwrap()).unwrap();
        for (i, f) in fm.factors().iter().enumerate() {
            let mut rng = stream(11, Purpose::Validation, &[m as u64, i as u64]);
            let cfg = CheckConfig {
                probe_states: 6,
                samples_per_pair: 3000,
                ..CheckConfig::default()
            };
            let report = check_model(f, &cfg, &mut rng).unwrap();
            assert!(report.passed(), "m={m} factor {i}: {:?}", report.failures);
            assert!(report.comparisons > 50);
        }
    }
}

/// The checker must catch a wrong model: here observation probabilities are reported for a
/// different rho than the one sampled with.
#[test]
fn model_checker_catches_a_mismatch() {
    struct Skewed(FactorModel, FactorModel);
    impl Pomdp for Skewed {
        type State = CellState;
        type Obs = u16;
        fn num_actions(&self) -> usize {
            self.0.num_actions()
        }
        fn discount(&self) -> f64 {
            0.9
        }
    }
    impl Explicit for Skewed {
        fn expected_reward(&self, s: &CellState, a: ActionId) -> f64 {
            self.0.expected_reward(s, a)
        }
        fn transitions(&self, s: &CellState, a: ActionId, out: &mut Vec<(CellState, f64)>) {
            self.0.transitions(s, a, out)
        }
        fn observations(&self, a: ActionId, n: &CellState, out: &mut Vec<(u16, f64)>) {
            self.1.observations(a, n, out)
        }
        fn observation_space(&self, a: ActionId) -> Vec<u16> {
            self.0.observation_space(a)
        }
        fn initial_distribution(&self, out: &mut Vec<(CellState, f64)>) {
            self.0.initial_distribution(out)
        }
        fn reward_bounds(&self) -> (f64, f64) {
            self.0.reward_bounds()
        }
    }
    impl Generative for Skewed {
        fn initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> CellState {
            // Start on top of object 0 so sense readings are informative.
            let s = self.0.initial_state(rng);
            let cells: Vec<usize> = s.values().iter().map(|&x| x as usize).collect();
            cell_state(cells[0], &cells)
        }
        fn step<R: Rng + ?Sized>(
            &self,
            s: &CellState,
            a: ActionId,
            rng: &mut R,
        ) -> Step<CellState, u16> {
            self.0.step(s, a, rng)
        }
    }
    let inst = instance(2, 3, 1);
    let mut other = (*inst).clone();
    other.rho = 0.2;
    let a = inst.factored(&Partition::canonical(2, 1).unwrap()).unwrap();
    let b = Arc::new(other)
        .factored(&Partition::canonical(2, 1).unwrap())
        .unwrap();
    let skewed = Skewed(a.factors()[0].clone(), b.factors()[0].clone());
    let mut rng = stream(5, Purpose::Validation, &[]);
    let report = check_model(&skewed, &CheckConfig::default(), &mut rng).unwrap();
    assert!(!report.passed());
}

#[test]
fn abstraction_only_hides_far_objects() {
    let inst = instance(3, 10, 2);
    let fm = inst.factored(&Partition::canonical(3, 1).unwrap()).unwrap();
    let f = &fm.factors()[0];
    let s = cell_state(5, &[5, 7, 1]);
    let a = f.abstract_state(&s, 2);
    assert_eq!(a.values(), &[5, 7, FAR]);
    assert_eq!(f.abstract_state(&a, 1).values(), &[5, FAR, FAR]);
}

#[test]
fn instance_validation_names_the_field() {
    let mut inst = (*instance(2, 4, 0)).clone();
    inst.r_o[1].pop();
    let e = inst.validate().unwrap_err().to_string();
    assert!(e.contains("r_o[1]"), "{e}");
    let mut inst = (*instance(2, 4, 0)).clone();
    inst.start = 9;
    assert!(inst
        .validate()
        .unwrap_err()
        .to_string()
        .contains("start = 9"));
    let mut inst = (*instance(2, 4, 0)).clone();
    inst.gamma = 1.0;
    assert!(inst.validate().unwrap_err().to_string().contains("gamma"));
}

/// A saved instance loads back bit for bit, so a run on the file repeats the original.
#[test]
fn json_round_trip_is_exact() {
    for seed in 0..20 {
        let inst = instance(4, 10, seed);
        let text = serde_json::to_string(&*inst).unwrap();
        let back: LineSense = serde_json::from_str(&text).unwrap();
        assert_eq!(&back, &*inst);
    }
}

#[test]
fn reward_range_is_below_the_a_priori_range() {
    let inst = instance(4, 10, 0);
    // By hand from the instance's tables: every cell and count, plus the noise band.
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for l in 0..inst.locations {
        for k in 0..=inst.objects {
            lo = lo.min(inst.r_s[l] + inst.r_o[l][k]);
            hi = hi.max(inst.r_s[l] + inst.r_o[l][k]);
        }
    }
    let expected = hi - lo + 2.0 * inst.noise_trunc;
    assert!(
        (inst.reward_range() - expected).abs() < 1e-12,
        "{} vs {expected}",
        inst.reward_range()
    );
    assert!(expected <= 1.0 + 40.0 + 0.6 + 1e-12, "{expected}");
}

/// `reward_sd` against the spread of realised one-step rewards drawn from the generative model
/// (the state from the prior, then a step), for every factor and action of every
/// factorisation of a 4-object instance; within 5 standard errors of the sample standard
/// deviation (delta method from the fourth central moment). Rock Sample likewise, whose
/// reward has no noise.
#[test]
fn reward_sd_matches_sampled_rewards() {
    use rademacher::domains::rock_sample::RockSample;
    use rademacher::model::object::{Factorisation, RewardScale};
    use rademacher::model::reward_sd;
    fn check<M: Explicit + Generative>(m: &M, a: ActionId, seed: u64) {
        let n = 40_000;
        let mut rng = stream(seed, Purpose::Figure, &[a as u64]);
        let r: Vec<f64> = (0..n)
            .map(|_| {
                let s = m.initial_state(&mut rng);
                m.step(&s, a, &mut rng).reward
            })
            .collect();
        let mean = r.iter().sum::<f64>() / n as f64;
        let m2 = r.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        let m4 = r.iter().map(|x| (x - mean).powi(4)).sum::<f64>() / n as f64;
        let sd = m2.sqrt();
        let se = ((m4 - m2 * m2).max(0.0) / n as f64).sqrt() / (2.0 * sd.max(1e-12));
        let exact = reward_sd(m, a);
        assert!(
            (exact - sd).abs() <= 5.0 * se + 1e-9,
            "action {a}: exact {exact} against sampled {sd} ± {se}"
        );
    }
    let inst = instance(4, 10, 3);
    for m in 1..=4 {
        let fm = inst.factored(&Partition::canonical(4, m).unwrap()).unwrap();
        for f in fm.factors() {
            for a in 0..f.num_actions() {
                check(f, a, 100 * m as u64 + a as u64);
            }
        }
    }
    let rs = Arc::new(RockSample::new(4, 3, false, 1).unwrap());
    let fm =
        Factorisation::new(rs, &Partition::canonical(3, 3).unwrap(), RewardScale::Split).unwrap();
    for f in fm.factors() {
        for a in 0..f.num_actions() {
            check(f, a, 7 + a as u64);
        }
    }
}

/// The observation model stated once: every derived joint model's reading list equals its
/// per-object likelihoods times a factor of the reading and known part alone (the toy at
/// every group size, Rock Sample, Joint Rock Sample, Tiger), and a model whose per-object
/// likelihood is off for one value is caught.
#[test]
fn observation_list_and_object_likelihoods_agree() {
    use rademacher::domains::rock_sample::RockSample;
    use rademacher::domains::tiger::Tiger;
    use rademacher::model::check::check_likelihoods;
    use rademacher::model::object::JointModel;
    use rademacher::model::ObjectFactored;
    let toy = JointModel::new(instance(3, 4, 5));
    assert_eq!(check_likelihoods(&toy, 1e-9), Vec::<String>::new());
    for joint in [false, true] {
        let rs = JointModel::new(Arc::new(RockSample::new(4, 3, joint, 1).unwrap()));
        assert_eq!(check_likelihoods(&rs, 1e-9), Vec::<String>::new());
    }
    assert!(check_likelihoods(&Tiger::default(), 1e-9).is_empty());

    /// Tiger whose per-object likelihood of the tiger on the right is halved for one reading.
    struct Off(Tiger);
    impl Pomdp for Off {
        type State = u8;
        type Obs = u8;
        fn num_actions(&self) -> usize {
            self.0.num_actions()
        }
        fn discount(&self) -> f64 {
            self.0.discount()
        }
    }
    impl Generative for Off {
        fn initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> u8 {
            self.0.initial_state(rng)
        }
        fn step<R: Rng + ?Sized>(&self, s: &u8, a: ActionId, rng: &mut R) -> Step<u8, u8> {
            self.0.step(s, a, rng)
        }
    }
    impl Explicit for Off {
        fn expected_reward(&self, s: &u8, a: ActionId) -> f64 {
            self.0.expected_reward(s, a)
        }
        fn transitions(&self, s: &u8, a: ActionId, out: &mut Vec<(u8, f64)>) {
            self.0.transitions(s, a, out)
        }
        fn observations(&self, a: ActionId, next: &u8, out: &mut Vec<(u8, f64)>) {
            self.0.observations(a, next, out)
        }
        fn observation_space(&self, a: ActionId) -> Vec<u8> {
            self.0.observation_space(a)
        }
        fn initial_distribution(&self, out: &mut Vec<(u8, f64)>) {
            self.0.initial_distribution(out)
        }
        fn reward_bounds(&self) -> (f64, f64) {
            self.0.reward_bounds()
        }
    }
    impl rademacher::model::SearchHints for Off {
        type Summary = ();
    }
    impl ObjectFactored for Off {
        fn num_objects(&self) -> usize {
            1
        }
        fn object_domain(&self, j: usize) -> usize {
            self.0.object_domain(j)
        }
        fn object_value(&self, s: &u8, j: usize) -> usize {
            self.0.object_value(s, j)
        }
        fn with_object(&self, s: &u8, j: usize, v: usize) -> u8 {
            self.0.with_object(s, j, v)
        }
        fn object_prior(&self, j: usize) -> Vec<f64> {
            self.0.object_prior(j)
        }
        fn object_transition(&self, s: &u8, a: ActionId, j: usize, v: usize) -> Vec<(usize, f64)> {
            self.0.object_transition(s, a, j, v)
        }
        fn object_likelihood(&self, next: &u8, a: ActionId, o: &u8, j: usize, v: usize) -> f64 {
            let l = self.0.object_likelihood(next, a, o, j, v);
            if v == 1 && *o == 0 {
                l / 2.0
            } else {
                l
            }
        }
        fn known_step(&self, s: &u8, a: ActionId) -> u8 {
            self.0.known_step(s, a)
        }
    }
    let bad = check_likelihoods(&Off(Tiger::default()), 1e-9);
    assert!(!bad.is_empty());
    assert!(bad[0].contains("O / prod_j O_j"), "{bad:?}");
}
