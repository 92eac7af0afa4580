//! `Solver::solve` allocates nothing once the solver is built and faer's matmul is warm.
//!
//! A counting global allocator wraps `System` in this test binary only. The binary holds a single
//! `#[test]`, so no other test thread can allocate while the count is taken.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use ddgame_backward::{Dims, Solver, SolverSettings};
use ddgame_game::Game;
use ddgame_hankel::{predictors_for_horizon, Predictors, RankOptions};
use ddgame_testkit::{paper_game, random_game, GameShape};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.realloc(ptr, layout, new_size) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn setup(game: &Game, t_max: usize) -> (Predictors, Solver) {
    let (pred, _) = predictors_for_horizon(&game.data, game.t_ini, t_max, &RankOptions::default())
        .expect("predictors");
    (
        pred,
        Solver::new(Dims::for_game(game, t_max), SolverSettings::default()),
    )
}

/// Allocations made by `solve` for each horizon in `horizons`, after one warm-up solve.
fn count(game: &Game, t_max: usize, horizons: &[usize]) -> Vec<(usize, usize)> {
    let (pred, mut solver) = setup(game, t_max);
    let costs = game.costs();
    solver.solve(&pred, costs, t_max).expect("warm-up solve");
    horizons
        .iter()
        .map(|&t| {
            let before = ALLOCATIONS.load(Ordering::SeqCst);
            let r = solver.solve(&pred, costs, t);
            let after = ALLOCATIONS.load(Ordering::SeqCst);
            r.expect("solve");
            (t, after - before)
        })
        .collect()
}

#[test]
fn solve_allocates_nothing_after_warm_up() {
    let horizons = [40, 17, 1, 40];
    let paper = paper_game(500, 1);
    let paper_counts = count(&paper, 40, &horizons);

    // A three-player game with a per-stage reference and discounts below one.
    let shape = GameShape {
        inputs: vec![1, 2, 1],
        outputs: 2,
        states: 3,
        horizon: 12,
        extra_t_ini: 0,
        trajectories: 2,
        varying_reference: true,
        unit_discount: false,
        seed: 7,
    };
    let rg = random_game(&shape);
    let random_counts = count(&rg.game, 12, &[12, 5, 1, 12]);

    assert!(
        paper_counts
            .iter()
            .chain(&random_counts)
            .all(|&(_, c)| c == 0),
        "allocations per solve (horizon, count): paper game {paper_counts:?}, \
         3-player game {random_counts:?}"
    );
}
