//! Multi-Object Search: the shipped maps, the loader's errors, the sensor, FIND, the model
//! checker, the factored update against the joint Bayes filter, the clustered world, the
//! history-only knowledge, and the planners against the baselines.

mod common;

use rademacher::domains::indoor_map::{Map, MAPS};
use rademacher::domains::mos::{Mos, MosObs, Robot, FIND, LOOK, RANGE, ROOM_MOVES};
use rademacher::model::check::{check_model, CheckConfig};
use rademacher::model::object::{ObjState, ObjectDomain};
use rademacher::model::{Generative, SearchHints};
use rademacher::params::ParamGuard;
use rademacher::planner::episode::{run_trial, run_trial_with, Baseline};
use rademacher::planner::{Budget, PlannerKind, Rollout, SearchParams};
use rademacher::rng::{stream, Purpose};
use std::sync::Arc;

/// Two rooms joined by a doorway: 16 free cells.
const SMALL: &str = "\
#######
#AAA#BB
#AAAABB
#AAA#BB
#######
";

fn small(objects: usize, accuracy: f64, sigma: f64) -> Mos {
    Mos::new(
        Map::parse("small", SMALL).unwrap(),
        objects,
        accuracy,
        sigma,
    )
    .unwrap()
}

#[test]
fn shipped_maps_have_about_500_free_cells_and_several_rooms() {
    for (name, _) in MAPS {
        let m = Map::load(name).unwrap();
        assert!(
            (450..=550).contains(&m.free_cells()),
            "{name}: {}",
            m.free_cells()
        );
        assert!(m.rooms.len() >= 6, "{name}: {} rooms", m.rooms.len());
        // Every room's centre is one of its cells, and every cell reaches every other.
        for &(_, c) in &m.rooms {
            assert!((c as usize) < m.free_cells());
        }
        let far = (0..m.free_cells()).map(|c| m.distance(0, c)).max().unwrap();
        assert!(far < u16::MAX as usize && far > 10, "{name}: {far}");
    }
}

#[test]
fn bad_maps_and_settings_get_one_line_errors() {
    let cases = [
        ("#A#\n#AA#\n", "line 2 is 4 characters wide, not 3"),
        ("#A.#\n", "'.' is neither '#' nor a room letter"),
        ("###\n", "has no free cell"),
        ("#A#B#\n", "cannot be reached"),
    ];
    for (text, needle) in cases {
        let e = Map::parse("m", text).unwrap_err().to_string();
        assert!(e.contains(needle) && !e.contains('\n'), "{e}");
    }
    let e = Map::load("no-such-map").unwrap_err().to_string();
    assert!(e.contains("office, hall, apartment, wing"), "{e}");
    let tiny = || Map::parse("tiny", "#AAA#\n").unwrap();
    let e = Mos::new(tiny(), 4, 1.0, 0.0).unwrap_err().to_string();
    assert!(e.contains("objects = 4") && e.contains("1..=3"), "{e}");
    let e = Mos::new(tiny(), 0, 1.0, 0.0).unwrap_err().to_string();
    assert!(e.contains("objects = 0"), "{e}");
    let e = Mos::new(tiny(), 1, 1.5, 0.0).unwrap_err().to_string();
    assert!(
        e.contains("sensor accuracy = 1.5") && e.contains("[0, 1]"),
        "{e}"
    );
    let e = Mos::new(tiny(), 1, -0.1, 0.0).unwrap_err().to_string();
    assert!(e.contains("sensor accuracy = -0.1"), "{e}");
    let e = Mos::new(tiny(), 1, 0.9, -1.0).unwrap_err().to_string();
    assert!(e.contains("sensor sigma = -1"), "{e}");
}

/// The fan holds the robot's cell, stays within range and 45 degrees, and walls block it.
#[test]
fn the_fan_is_bounded_by_range_angle_and_walls() {
    let d = Mos::new(Map::load("office").unwrap(), 1, 1.0, 0.0).unwrap();
    let map = d.map();
    for c in (0..map.free_cells()).step_by(37) {
        let (x, y) = map.cell(c);
        for dir in 0..4 {
            let fan = d.fan(c, dir);
            assert!(fan.iter().any(|e| e.0 as usize == c), "own cell");
            for &(e, _) in fan {
                let (ex, ey) = map.cell(e as usize);
                let (dx, dy) = (ex - x, ey - y);
                assert!(dx * dx + dy * dy <= RANGE * RANGE);
                let ahead = [(-dy), dx, dy, -dx][dir];
                let side = [dx.abs(), dy.abs(), dx.abs(), dy.abs()][dir];
                assert!(
                    ahead >= side,
                    "cell {e} outside the 45-degree fan of {c} facing {dir}"
                );
            }
        }
    }
    // In the small map, looking east from the west room, the wall at column 4 hides the east
    // room's first row, and the doorway row shows it.
    let d = small(1, 1.0, 0.0);
    let m = d.map();
    let east = |x, y| -> Vec<usize> {
        d.fan(m.at(x, y).unwrap(), 1)
            .iter()
            .map(|e| e.0 as usize)
            .collect()
    };
    assert!(
        !east(2, 1).contains(&m.at(5, 1).unwrap()),
        "seen through the wall"
    );
    assert!(east(2, 2).contains(&m.at(5, 2).unwrap()) && east(2, 2).contains(&m.at(6, 2).unwrap()));
}

/// For every object value and action, the codes' probabilities sum to 1; a noiseless sensor
/// reads the true cell in the fan and NULL outside it; a noisy one spreads the detection.
#[test]
fn readings_are_distributions_and_the_noise_settings_act() {
    for (acc, sigma) in [(1.0, 0.0), (0.95, 0.5), (0.9, 1.0)] {
        let d = small(1, acc, sigma);
        let mut out = Vec::new();
        for cell in 0..d.map().free_cells() {
            let k = Robot { cell: cell as u16 };
            for a in 0..d.num_actions() {
                for v in 0..d.object_domain(0) as u16 {
                    d.observations(&k, a, &[0], &[v], &mut out);
                    let total: f64 = out.iter().map(|x| x.1).sum();
                    assert!(
                        (total - 1.0).abs() < 1e-12,
                        "{acc}/{sigma} {a} {v}: {total}"
                    );
                    for (o, p) in &out {
                        let q = d.object_likelihood(&k, a, o, 0, v);
                        assert!((p - q).abs() < 1e-12);
                    }
                }
            }
        }
    }
    let d = small(1, 1.0, 0.0);
    let here = d.map().at(2, 2).unwrap();
    let k = Robot { cell: here as u16 };
    let mut o: MosObs = [0; 16];
    o[0] = here as u16 + 2;
    assert_eq!(
        d.object_likelihood(&k, LOOK + 1, &o, 0, 2 * here as u16),
        1.0
    );
    let noisy = small(1, 0.9, 1.0);
    let p = noisy.object_likelihood(&k, LOOK + 1, &o, 0, 2 * here as u16);
    assert!(p > 0.1 && p < 0.9, "{p}");
    o[0] = 0;
    assert!((noisy.object_likelihood(&k, LOOK + 1, &o, 0, 2 * here as u16) - 0.1).abs() < 1e-12);
}

/// FIND pays +1000 per object not yet found in the robot's cell, -1000 when there is none,
/// marks them found, and the episode ends when every object is found.
#[test]
fn find_rewards_marks_and_ends() {
    let d = small(2, 1.0, 0.0);
    let m = d.clone().joint_model();
    let c = d.initial_known().cell;
    let other = (c + 1) % d.map().free_cells() as u16;
    let r = |vals: &[u16]| d.group_reward(&Robot { cell: c }, FIND, &[0, 1], vals);
    assert_eq!(r(&[2 * c, 2 * other]), 1000.0);
    assert_eq!(r(&[2 * c, 2 * c]), 2000.0);
    assert_eq!(r(&[2 * other, 2 * other]), -1000.0);
    assert_eq!(
        r(&[2 * c + 1, 2 * other]),
        -1000.0,
        "an object found before"
    );
    let s = ObjState::new(d.initial_known(), &[2 * c, 2 * other]);
    let mut rng = stream(1, Purpose::Validation, &[]);
    let st = m.step(&s, FIND, &mut rng);
    assert_eq!(st.next.values(), &[2 * c + 1, 2 * other]);
    assert_eq!((st.obs[0], st.obs[1]), (1, 0), "FIND reports what is found");
    assert!(!m.is_terminal(&st.next));
    let both = ObjState::new(d.initial_known(), &[2 * c + 1, 2 * other + 1]);
    assert!(m.is_terminal(&both));
    // Every other action costs 10, and a move 1 more per cell.
    assert_eq!(d.shared_reward(&Robot { cell: c }, LOOK), -10.0);
    let room = ROOM_MOVES + 1;
    let dist = d.map().distance(c as usize, d.map().rooms[1].1 as usize);
    assert_eq!(
        d.shared_reward(&Robot { cell: c }, room),
        -10.0 - dist as f64
    );
}

fn cfg() -> CheckConfig {
    CheckConfig {
        probe_states: 6,
        max_walk: 8,
        samples_per_pair: 3000,
        ..CheckConfig::default()
    }
}

#[test]
fn joint_factor_and_product_models_pass_the_model_checker() {
    for (n, acc, sigma) in [(1, 0.9, 1.0), (2, 0.95, 0.5)] {
        let m = small(n, acc, sigma).joint_model();
        let r = check_model(&m, &cfg(), &mut stream(2, Purpose::Validation, &[n as u64])).unwrap();
        assert!(
            r.passed(),
            "{n}: {:?}",
            &r.failures[..r.failures.len().min(3)]
        );
        assert!(r.comparisons > 20, "only {} comparisons", r.comparisons);
    }
    common::checks_factor_and_product(Arc::new(small(2, 0.9, 1.0)), &cfg(), 3);
}

/// OO-POMCP's per-object update equals the joint Bayes update over all 32^2 values of
/// two objects on the small map, along random episodes with a noisy sensor.
#[test]
fn factored_update_equals_joint_bayes_with_two_objects() {
    common::factored_update_equals_joint_bayes(&small(2, 0.9, 1.0).joint_model(), 4, 25, 5);
}

/// Clustered worlds put objects closer together than the uniform prior does: the mean
/// pairwise path distance of 8 objects, over 300 worlds each, differs by more than 5 combined
/// standard errors.
#[test]
fn clustered_worlds_are_tighter_than_the_prior() {
    let d = Mos::new(Map::load("office").unwrap(), 8, 1.0, 0.0).unwrap();
    let m = d.clone().joint_model();
    let spread = |s: &ObjState<Robot>| {
        let v = s.values();
        let mut sum = 0.0;
        for i in 0..8 {
            for j in i + 1..8 {
                sum += d.map().distance((v[i] / 2) as usize, (v[j] / 2) as usize) as f64;
            }
        }
        sum / 28.0
    };
    let mut rng = stream(6, Purpose::Validation, &[]);
    let world: Vec<f64> = (0..300)
        .map(|_| spread(&m.true_initial_state(&mut rng)))
        .collect();
    let prior: Vec<f64> = (0..300)
        .map(|_| spread(&m.initial_state(&mut rng)))
        .collect();
    let (mw, sw) = rademacher::stats::mean_se(world.iter().copied());
    let (mp, sp) = rademacher::stats::mean_se(prior.iter().copied());
    assert!(
        mp - mw > 5.0 * (sw * sw + sp * sp).sqrt(),
        "{mw} ± {sw} vs {mp} ± {sp}"
    );
    for s in (0..20).map(|_| m.true_initial_state(&mut rng)) {
        assert!(s
            .values()
            .iter()
            .all(|v| v % 2 == 0 && ((v / 2) as usize) < d.map().free_cells()));
    }
}

/// `fig4-mos` pairs trial t of every condition on a map: the true world a trial draws depends
/// on the map, the object count and the trial's stream, never on the sensor.
#[test]
fn the_true_world_does_not_depend_on_the_sensor() {
    let world = |accuracy: f64, sigma: f64, t: u64| {
        let m = Mos::new(Map::load("hall").unwrap(), 5, accuracy, sigma)
            .unwrap()
            .joint_model();
        m.true_initial_state(&mut stream(3, Purpose::Planner, &[t, 0]))
            .values()
            .to_vec()
    };
    for t in 0..10 {
        let exact = world(1.0, 0.0, t);
        assert_eq!(exact, world(0.95, 0.5, t), "trial {t}");
        assert_eq!(exact, world(0.9, 1.0, t), "trial {t}");
    }
    assert_ne!(world(1.0, 0.0, 0), world(1.0, 0.0, 1));
}

/// The preferred actions read the history summary and the robot's cell only: two states that
/// share both, with objects elsewhere, get the same preferred set; a detection leads to FIND
/// in its cell and to moves towards it elsewhere.
#[test]
fn preferred_actions_come_from_the_history() {
    let d = small(2, 1.0, 0.0);
    let m = d.clone().joint_model();
    let start = d.initial_known();
    let mut k = m.initial_summary();
    let (mut legal, mut p1, mut p2) = (Vec::new(), Vec::new(), Vec::new());
    let s1 = ObjState::new(start, &[0, 2]);
    let s2 = ObjState::new(start, &[26, 20]);
    m.legal_actions(&s1, &mut legal);
    m.preferred_actions(&k, &s1, &legal, &mut p1);
    m.preferred_actions(&k, &s2, &legal, &mut p2);
    assert_eq!(p1, p2);
    assert!(p1
        .iter()
        .all(|&a| (LOOK..FIND).contains(&a) || a >= ROOM_MOVES));
    // A reading of object 0 two cells east of the robot.
    let (x, y) = d.map().cell(start.cell as usize);
    let target = d.map().at(x + 1, y).unwrap();
    let mut o: MosObs = [0; 16];
    o[0] = target as u16 + 2;
    m.update_summary(&mut k, LOOK + 1, &o, &s1);
    m.preferred_actions(&k, &s1, &legal, &mut p1);
    m.preferred_actions(&k, &s2, &legal, &mut p2);
    assert_eq!(p1, p2);
    assert_eq!(p1, vec![1], "move east towards the detection");
    let there = ObjState::new(
        Robot {
            cell: target as u16,
        },
        &[0, 2],
    );
    m.legal_actions(&there, &mut legal);
    m.preferred_actions(&k, &there, &legal, &mut p1);
    assert_eq!(p1, vec![FIND]);
    // FIND reports it found: no longer a target.
    o[0] = 1;
    m.update_summary(&mut k, FIND, &o, &there);
    m.preferred_actions(&k, &there, &legal, &mut p1);
    assert!(!p1.contains(&FIND));
}

/// On a shipped map with 2 objects, OO-POMCP scores above Random and Known at least matches
/// OO-POMCP; the margins are tested against 2 combined standard errors.
#[test]
fn planners_beat_random_and_known_leads() {
    let d = Mos::new(Map::load("office").unwrap(), 2, 1.0, 0.0).unwrap();
    let m = d.joint_model();
    let mut p = SearchParams::new(Budget::Sims(400));
    p.ucb = 500.0;
    p.rollout = Rollout::Smart;
    p.max_depth = Some(40);
    let p = p.check().unwrap();
    let trials = 12;
    let run = |f: &dyn Fn(usize) -> f64| -> (f64, f64) {
        rademacher::stats::mean_se((0..trials).map(f).collect::<Vec<_>>().into_iter())
    };
    let steps = 120;
    let oo = run(&|t| run_trial(&m, PlannerKind::OoPomcp, &p, steps, 7, t).undiscounted_return);
    let random = run(&|t| {
        run_trial_with(
            &m,
            Some(Baseline::Random),
            PlannerKind::OoPomcp,
            &p,
            steps,
            7,
            t,
        )
        .undiscounted_return
    });
    let known = run(&|t| {
        run_trial_with(
            &m,
            Some(Baseline::Known),
            PlannerKind::OoPomcp,
            &p,
            steps,
            7,
            t,
        )
        .undiscounted_return
    });
    let se = |a: (f64, f64), b: (f64, f64)| (a.1 * a.1 + b.1 * b.1).sqrt();
    assert!(
        oo.0 - random.0 > 2.0 * se(oo, random),
        "OO {oo:?} vs Random {random:?}"
    );
    assert!(
        known.0 - oo.0 > -2.0 * se(known, oo),
        "Known {known:?} vs OO {oo:?}"
    );
    assert!(known.0 > 1500.0, "Known finds both objects: {known:?}");
}

/// `plan` refuses bad MOS and CDAP settings with one line and a non-zero exit, writing nothing.
#[test]
fn plan_refuses_bad_mos_and_cdap_input() {
    let dir = tempfile::tempdir().unwrap();
    let bad_map = dir.path().join("bad.txt");
    std::fs::write(&bad_map, "#A#\n#A?\n").unwrap();
    let json = dir.path().join("out.json");
    let bad_map = bad_map.to_str().unwrap();
    let cases: [(&[&str], &str); 8] = [
        (
            &["--domain", "mos", "--map", "nowhere"],
            "is not a shipped map",
        ),
        (
            &["--domain", "mos", "--map", bad_map],
            "neither '#' nor a room letter",
        ),
        (&["--domain", "mos", "--objects", "17"], "objects = 17"),
        (
            &["--domain", "mos", "--sensor-accuracy", "1.2"],
            "sensor accuracy = 1.2",
        ),
        (
            &["--domain", "mos", "--sensor-accuracy", "-0.5"],
            "sensor accuracy = -0.5",
        ),
        (
            &["--domain", "mos", "--sensor-sigma", "-1"],
            "sensor sigma = -1",
        ),
        (
            &["--domain", "cdap", "--pedestrians", "0"],
            "pedestrians = 0",
        ),
        (&["--domain", "cdap", "--pedestrians", "16"], "1..=15"),
    ];
    for (args, needle) in cases {
        let mut all = vec![
            "plan",
            "--planner",
            "oo-pomcp",
            "--sims",
            "5",
            "--trials",
            "1",
        ];
        all.extend_from_slice(args);
        common::rejects(&all, &[needle], Some(&json));
    }
}
