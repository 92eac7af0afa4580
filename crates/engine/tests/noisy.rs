//! Noisy records with default options: the must-show cells of the noisy-data work.
//!
//! On the paper's system, one data set each (`simulate --seed 1 --output-noise σ`: white
//! Gaussian noise of σ times the clean outputs' RMS on every offline output and on the initial
//! window's outputs), `sweep --t-max 50` with default options answers, and the learned T = 50
//! policy played on the true system from x_1 has a relative ε-Nash gap (max over the players of
//! the best deviation's saving over |J^i|) and a cost error (max_i |J^i − J^i_FNE|/|J^i_FNE|)
//! within the targets below. They are about 1.5 times what subspace identification reaches on
//! such data; over ten data sets per cell they are met in 80–90 % of the records (the study in
//! docs/noisy-data.md).

mod common;

use common::noisy_paper;
use ddgame_engine::{sweep, SweepDoc, SweepOptions};

fn learned_policy(doc: &SweepDoc) -> (f64, f64) {
    let h = &doc
        .true_system
        .as_ref()
        .expect("the system is known")
        .horizons[49];
    let gap = h
        .relative_regret
        .iter()
        .map(|r| r.expect("bounded"))
        .fold(0.0, f64::max);
    let known = doc.known_cost.as_ref().unwrap();
    let cost = h
        .cost
        .iter()
        .zip(known)
        .map(|(c, k)| (c.unwrap() - k.unwrap()).abs() / k.unwrap().abs())
        .fold(0.0, f64::max);
    (gap, cost)
}

#[test]
fn default_options_meet_the_targets_on_noisy_records() {
    for (samples, sigma, gap_target, cost_target) in [
        (2000, 1e-3, 2e-7, 8e-4),
        (2000, 1e-2, 3e-5, 1.3e-2),
        (10_000, 1e-2, 3e-6, 4e-3),
        (10_000, 0.1, 5e-4, 4e-2),
        (500, 1e-2, 1e-4, 1.2e-2),
    ] {
        let game = noisy_paper(samples, sigma, 1);
        let doc = sweep(
            &game,
            &SweepOptions {
                t_max: 50,
                ..Default::default()
            },
            None,
        )
        .unwrap_or_else(|e| panic!("N = {samples}, σ = {sigma}: {e}"));
        assert_eq!(doc.estimate.order, 3);
        let (gap, cost) = learned_policy(&doc);
        eprintln!("N = {samples}, σ = {sigma}: ε-Nash gap {gap:.2e}, cost error {cost:.2e}");
        assert!(
            gap <= gap_target,
            "N = {samples}, σ = {sigma}: gap {gap:e} > {gap_target:e}"
        );
        assert!(
            cost <= cost_target,
            "N = {samples}, σ = {sigma}: cost error {cost:e} > {cost_target:e}"
        );
    }
}
