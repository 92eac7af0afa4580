//! `ProblemFile::from_game`: the problem file of a game reads back as the same game, bit for bit.

use std::path::Path;

use ddgame_game::problem::ProblemFile;
use ddgame_game::{Game, Reference};
use faer::Mat;

fn same(a: &Game, b: &Game) {
    assert_eq!(a.t_ini, b.t_ini);
    assert_eq!(a.players.len(), b.players.len());
    for (p, q) in a.players.iter().zip(&b.players) {
        assert_eq!(p.name, q.name);
        assert_eq!(p.inputs, q.inputs);
        assert_eq!(p.q, q.q);
        assert_eq!(p.r, q.r);
        assert_eq!(p.discount.to_bits(), q.discount.to_bits());
        assert_eq!(p.reference, q.reference);
    }
    assert_eq!(a.data.len(), b.data.len());
    for (v, w) in a.data.iter().zip(&b.data) {
        assert_eq!(v.u, w.u);
        assert_eq!(v.y, w.y);
    }
    assert_eq!(a.initial.u, b.initial.u);
    assert_eq!(a.initial.y, b.initial.y);
    match (&a.system, &b.system) {
        (Some(s), Some(t)) => {
            assert_eq!((&s.a, &s.b, &s.c, &s.d), (&t.a, &t.b, &t.c, &t.d));
            assert_eq!(s.x1, t.x1);
        }
        (None, None) => {}
        _ => panic!("one game has a system, the other not"),
    }
}

#[test]
fn the_paper_problem_reads_back_as_the_same_game() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../testdata/paper");
    let game = ProblemFile::load(&root.join("problem.json")).unwrap();
    let file = ProblemFile::from_game(&game);
    // Through JSON text as well: what a Python user saves is what the command line reads.
    let text = serde_json::to_string(&file).unwrap();
    let back = ProblemFile::from_json(&text)
        .unwrap()
        .into_game(Path::new("."))
        .unwrap();
    same(&game, &back);
}

#[test]
fn per_stage_references_and_a_missing_system_survive() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../testdata/paper");
    let mut game = ProblemFile::load(&root.join("problem.json")).unwrap();
    game.system = None;
    game.players[1].reference =
        Reference::PerStage(Mat::from_fn(2, 4, |i, t| (i as f64) - 0.25 * t as f64));
    let back = ProblemFile::from_game(&game)
        .into_game(Path::new("."))
        .unwrap();
    same(&game, &back);
    let file = ProblemFile::from_game(&game);
    assert!(file.system.is_none());
    assert_eq!(file.players[0].name.as_deref(), Some("player 1"));
}
