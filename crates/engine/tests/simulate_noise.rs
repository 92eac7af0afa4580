//! `simulate`'s noise: the level it states, where it lands, and its seeds.

use std::path::Path;

use ddgame_engine::{simulate, ErrorKind, ProcessChannel, SimulateOptions};
use ddgame_game::{problem::ProblemFile, Game};
use faer::Mat;

fn run(opts: &SimulateOptions) -> Game {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../testdata/paper/system.json");
    let file = ProblemFile::read(&path).unwrap();
    simulate(file, opts)
        .unwrap()
        .into_game(Path::new("."))
        .unwrap()
}

fn opts(output: f64, process: f64) -> SimulateOptions {
    SimulateOptions {
        lengths: vec![4000, 1000],
        seed: 3,
        initial_state: Some(vec![-1.0, -1.0, -1.0]),
        keep_initial_inputs: true,
        output_noise: output,
        process_noise: process,
        ..Default::default()
    }
}

fn outputs(g: &Game) -> Vec<Mat<f64>> {
    g.data.iter().map(|t| t.y.to_mat()).collect()
}

fn rms(ms: &[Mat<f64>]) -> f64 {
    let (sq, n) = ms.iter().fold((0.0, 0), |(s, n), m| {
        (s + m.squared_norm_l2(), n + m.nrows() * m.ncols())
    });
    (sq / n as f64).sqrt()
}

/// `--output-noise S` adds white noise of S·RMS(clean outputs) to every offline output and to
/// the initial window's outputs, and nothing to the inputs; the sample standard deviation of
/// 10⁴ draws is within 4 % (about 3/√(2·10⁴) per output).
#[test]
fn output_noise_has_the_stated_level_and_lands_on_the_outputs_only() {
    let (clean, noisy) = (run(&opts(0.0, 0.0)), run(&opts(0.05, 0.0)));
    let (yc, yn) = (outputs(&clean), outputs(&noisy));
    let diff: Vec<Mat<f64>> = yn.iter().zip(&yc).map(|(a, b)| a - b).collect();
    let level = rms(&diff) / rms(&yc);
    assert!((level / 0.05 - 1.0).abs() < 0.04, "level {level}");
    for (a, b) in noisy.data.iter().zip(&clean.data) {
        assert_eq!(a.u, b.u);
    }
    assert_eq!(noisy.initial.u, clean.initial.u);
    let window = (&noisy.initial.y - &clean.initial.y).norm_max();
    assert!(window > 0.0 && window < 6.0 * 0.05 * rms(&yc), "{window}");
    // Lag-one autocorrelation of white noise: O(1/√N).
    let d = &diff[0];
    let lag1: f64 = (1..d.nrows())
        .map(|k| d[(k, 0)] * d[(k - 1, 0)])
        .sum::<f64>()
        / (0..d.nrows()).map(|k| d[(k, 0)] * d[(k, 0)]).sum::<f64>();
    assert!(lag1.abs() < 0.06, "lag-one autocorrelation {lag1}");
}

/// Process noise enters the dynamics: the outputs move by a coloured signal (the system's
/// response), inputs unchanged; the channel is a choice.
#[test]
fn process_noise_goes_through_the_dynamics() {
    let clean = outputs(&run(&opts(0.0, 0.0)));
    for channel in [ProcessChannel::Input, ProcessChannel::State] {
        let mut o = opts(0.0, 0.1);
        o.process_channel = channel;
        let moved = outputs(&run(&o));
        let d = &moved[0] - &clean[0];
        let lag1: f64 = (1..d.nrows())
            .map(|k| d[(k, 0)] * d[(k - 1, 0)])
            .sum::<f64>()
            / (0..d.nrows()).map(|k| d[(k, 0)] * d[(k, 0)]).sum::<f64>();
        assert!(d.norm_max() > 0.0);
        assert!(lag1 > 0.2, "{channel:?}: lag-one autocorrelation {lag1}");
    }
}

/// The same seeds give the same record; `--noise-seed` changes the noise and keeps the inputs.
#[test]
fn seeds_reproduce_and_separate() {
    let a = run(&opts(0.05, 0.0));
    assert_eq!(outputs(&a), outputs(&run(&opts(0.05, 0.0))));
    let mut o = opts(0.05, 0.0);
    o.noise_seed = Some(99);
    let b = run(&o);
    assert_eq!(a.data[0].u, b.data[0].u);
    assert_ne!(outputs(&a), outputs(&b));
}

#[test]
fn negative_levels_are_refused() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../testdata/paper/system.json");
    for (o, flag) in [
        (opts(-0.1, 0.0), "--output-noise"),
        (opts(0.0, -1.0), "--process-noise"),
    ] {
        let e = simulate(ProblemFile::read(&path).unwrap(), &o).unwrap_err();
        assert_eq!(e.kind, ErrorKind::Input);
        assert!(e.message.starts_with(flag), "{}", e.message);
    }
}
