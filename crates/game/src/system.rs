//! The known system x_{t+1} = A x_t + B u_t, y_t = C x_t + D u_t (eq. 2.1).

use faer::{Col, Mat, MatRef};
use rand::{Rng, SeedableRng};

/// A known linear system and the state x_1 matched with the initial window.
#[derive(Clone, Debug)]
pub struct System {
    /// A (n × n).
    pub a: Mat<f64>,
    /// B (n × m).
    pub b: Mat<f64>,
    /// C (p × n).
    pub c: Mat<f64>,
    /// D (p × m).
    pub d: Mat<f64>,
    /// x_1, the state at stage 1 (matched with the initial window), when given.
    pub x1: Option<Col<f64>>,
}

impl System {
    /// n, the state dimension.
    pub fn n(&self) -> usize {
        self.a.nrows()
    }

    /// m, the input dimension.
    pub fn m(&self) -> usize {
        self.b.ncols()
    }

    /// p, the output dimension.
    pub fn p(&self) -> usize {
        self.c.nrows()
    }

    /// Runs the system from `x0` on the inputs `u` (len × m, row k = u at step k + 1).
    /// Returns the outputs (len × p) and the state after the last step.
    pub fn simulate(&self, x0: faer::ColRef<'_, f64>, u: MatRef<'_, f64>) -> (Mat<f64>, Col<f64>) {
        self.simulate_disturbed(x0, u, None)
    }

    /// [`System::simulate`] with process noise: x_{k+1} = A x_k + B u_k + G w_k for
    /// `disturbance` = (G, w), G n × q and w len × q (row k = w_k).
    pub fn simulate_disturbed(
        &self,
        x0: faer::ColRef<'_, f64>,
        u: MatRef<'_, f64>,
        disturbance: Option<(MatRef<'_, f64>, MatRef<'_, f64>)>,
    ) -> (Mat<f64>, Col<f64>) {
        let mut x = x0.to_owned();
        let mut y = Mat::zeros(u.nrows(), self.p());
        for k in 0..u.nrows() {
            let uk = u.row(k).transpose();
            let yk = &self.c * &x + &self.d * uk;
            y.row_mut(k).copy_from(yk.transpose());
            x = &self.a * &x + &self.b * uk;
            if let Some((g, w)) = disturbance {
                x += g * w.row(k).transpose();
            }
        }
        (y, x)
    }
}

/// `len × cols` independent Gaussian samples of standard deviation `std`, from a seeded
/// generator (reproducible noise for simulated records).
pub fn gaussian_noise(seed: u64, len: usize, cols: usize, std: f64) -> Mat<f64> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut w = Mat::zeros(len, cols);
    for k in 0..len {
        for j in 0..cols {
            let z: f64 = rng.sample(rand_distr::StandardNormal);
            w[(k, j)] = std * z;
        }
    }
    w
}

/// `len × m` inputs drawn uniformly from [−range, range] with a seeded generator, so that
/// data sets are reproducible.
pub fn uniform_inputs(seed: u64, len: usize, m: usize, range: f64) -> Mat<f64> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut u = Mat::zeros(len, m);
    for k in 0..len {
        for j in 0..m {
            u[(k, j)] = rng.random_range(-range..=range);
        }
    }
    u
}
