//! Paired difference of two `rademacher plan` records, `B - A`, trial by trial: trial t of
//! every run with the same seed plays the same start state, so the difference of the means is
//! estimated from the per-trial differences (the test the Figure 4 summaries use,
//! [`rademacher::experiment::sweep::paired`]). Prints both means, the difference over the
//! trials both records have, its standard error and z, for discounted and undiscounted return.
//!
//! `cargo run --release --example paired_records -- A.json B.json`
use rademacher::experiment::plan::load_record;
use rademacher::experiment::sweep::paired::{paired, PointTrials};
use rademacher::stats::mean_se;
use std::path::Path;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [a, b] = args.as_slice() else {
        eprintln!("error: give two plan records, A.json and B.json (prints B - A)");
        std::process::exit(2);
    };
    let load = |p: &str| {
        load_record(Path::new(p)).unwrap_or_else(|e| {
            eprintln!("error: {e}");
            std::process::exit(2)
        })
    };
    let (ra, rb) = (load(a), load(b));
    if ra.header.seed != rb.header.seed {
        eprintln!(
            "error: the records' seeds differ ({} and {}): their trials are not paired",
            ra.header.seed, rb.header.seed
        );
        std::process::exit(2);
    }
    type Score = fn(&rademacher::planner::episode::TrialResult) -> f64;
    let scores: [(&str, Score); 2] = [
        ("discounted return", |t| t.discounted_return),
        ("undiscounted return", |t| t.undiscounted_return),
    ];
    for (what, score) in scores {
        let point = |r: &rademacher::experiment::plan::PlanRecord, name: &str| PointTrials {
            series: 0,
            sims: 0,
            count: None,
            record: name.to_string(),
            returns: r.trials.iter().map(|t| (t.trial, score(t))).collect(),
        };
        let (pa, pb) = (point(&ra, a), point(&rb, b));
        let (ma, sa) = mean_se(pa.returns.iter().map(|x| x.1));
        let (mb, sb) = mean_se(pb.returns.iter().map(|x| x.1));
        println!(
            "{what}: A {ma:.2} ± {sa:.2} ({} trials), B {mb:.2} ± {sb:.2} ({} trials)",
            pa.returns.len(),
            pb.returns.len()
        );
        match paired(format!("{what}: B - A"), &pa, &pb) {
            Some(p) => println!(
                "  B - A over {} pairs: {:+.2} ± {:.2} (paired z {})",
                p.pairs,
                p.diff,
                p.se,
                p.z.map_or("-".into(), |z| format!("{z:+.1}"))
            ),
            None => println!("  fewer than two trials in both records"),
        }
    }
}
