//! The start states a `plan` run plays on Rock Sample, by seed and trial: the rocks drawn good.
//! It reproduces `plan --domain rocksample --size M,N --seed S --trials T`'s true start states
//! (trial `t` of seed `s` draws its world from the planner stream `[t, 0]`), so that a
//! record's returns can be read against how many rocks were good.
//!
//! `cargo run --release --example rs_start_states M N FIRST_SEED LAST_SEED TRIALS`
//! prints one line a (seed, trial): `seed trial good_count bits` (bit i: rock i good).
use rademacher::domains::rock_sample::RockSample;
use rademacher::model::Generative;
use rademacher::rng::{stream, Purpose};

fn main() {
    let args: Vec<u64> = std::env::args()
        .skip(1)
        .map(|a| a.parse::<u64>())
        .collect::<Result<_, _>>()
        .unwrap_or_else(|_| {
            eprintln!("error: arguments must be whole numbers: M N FIRST_SEED LAST_SEED TRIALS");
            std::process::exit(2);
        });
    let [size, rocks, first, last, trials] = args[..] else {
        eprintln!(
            "error: {} arguments given: allowed exactly 5, M N FIRST_SEED LAST_SEED TRIALS",
            args.len()
        );
        std::process::exit(2);
    };
    let m = match RockSample::new(size as usize, rocks as usize, false, first) {
        Ok(d) => d.joint_model(),
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(2);
        }
    };
    for seed in first..=last {
        for t in 0..trials {
            let mut env = stream(seed, Purpose::Planner, &[t, 0]);
            let s = m.true_initial_state(&mut env);
            let bits: String = s
                .values()
                .iter()
                .map(|v| if *v == 1 { '1' } else { '0' })
                .collect();
            let good = bits.matches('1').count();
            println!("{seed} {t} {good} {bits}");
        }
    }
}
