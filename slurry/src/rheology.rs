//! Apparent viscosity from the wall shear stress, with a block-averaged error.
//!
//! η_app = <τ_w> / γ̇ (paper section 4.1), τ_w the mean of both walls'
//! area-averaged shear stress, averaged over the window t >= t_avg;
//! η_r = η_app / μ_f. The standard error of the mean comes from blocking
//! (Flyvbjerg & Petersen 1989, J. Chem. Phys. 91, 461): the series is halved
//! by pairing neighbours until fewer than 8 blocks remain, and the largest
//! error estimate over the levels is taken (the plateau for a correlated
//! series, conservative before it).

/// Mean and standard error of the mean of a correlated series.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeanError {
    /// Mean.
    pub mean: f64,
    /// Standard error of the mean (NaN if fewer than 2 samples).
    pub stderr: f64,
    /// Number of samples used.
    pub samples: usize,
}

/// Blocked mean and standard error of `x` (Flyvbjerg & Petersen 1989).
pub fn blocked_mean(x: &[f64]) -> MeanError {
    let n = x.len();
    if n == 0 {
        return MeanError {
            mean: f64::NAN,
            stderr: f64::NAN,
            samples: 0,
        };
    }
    let mean = x.iter().sum::<f64>() / n as f64;
    let mut level: Vec<f64> = x.to_vec();
    let mut stderr = f64::NAN;
    while level.len() >= 8 || (stderr.is_nan() && level.len() >= 2) {
        let m = level.len() as f64;
        let lm = level.iter().sum::<f64>() / m;
        let var = level.iter().map(|v| (v - lm) * (v - lm)).sum::<f64>() / (m - 1.0);
        let se = (var / m).sqrt();
        stderr = if stderr.is_nan() { se } else { stderr.max(se) };
        level = level.chunks_exact(2).map(|p| 0.5 * (p[0] + p[1])).collect();
    }
    MeanError {
        mean,
        stderr,
        samples: n,
    }
}

/// Mean and sample standard deviation of the finite values (NaN where none, or fewer than
/// two for the deviation).
pub fn mean_spread(x: impl Iterator<Item = f64>) -> (f64, f64) {
    let v: Vec<f64> = x.filter(|x| x.is_finite()).collect();
    let n = v.len() as f64;
    if v.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let mean = v.iter().sum::<f64>() / n;
    let spread = if v.len() < 2 {
        f64::NAN
    } else {
        (v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0)).sqrt()
    };
    (mean, spread)
}

/// Batch size of [`mser_truncation`] (MSER-5).
pub const MSER_BATCH: usize = 5;

/// End of the start-up transient by the MSER-5 rule (White 1997, Simulation 69, 323; White,
/// Cobb & Spratt 2000, Proc. Winter Simulation Conf.): the series is cut into batches of
/// [`MSER_BATCH`] samples with means b_1 … b_m, and the truncation d (in batches, at most
/// m/2) minimises the marginal standard error
/// MSER(d) = Σ_{i>d} (b_i − mean_{>d})² / (m − d)²,
/// which trades the bias of the kept transient against the variance lost with the cut.
/// Returns the index of the first sample to keep (0 for fewer than 2 batches).
pub fn mser_truncation(x: &[f64]) -> usize {
    let b: Vec<f64> = x
        .chunks_exact(MSER_BATCH)
        .map(|c| c.iter().sum::<f64>() / MSER_BATCH as f64)
        .collect();
    let m = b.len();
    if m < 2 {
        return 0;
    }
    // Suffix sums make every d O(1).
    let mut best = (f64::INFINITY, 0usize);
    let (mut s1, mut s2) = (0.0, 0.0);
    let mut stats = vec![(0.0, 0.0); m];
    for i in (0..m).rev() {
        s1 += b[i];
        s2 += b[i] * b[i];
        stats[i] = (s1, s2);
    }
    for (d, &(s1, s2)) in stats.iter().enumerate().take(m / 2 + 1) {
        let k = (m - d) as f64;
        let ss = (s2 - s1 * s1 / k).max(0.0);
        let e = ss / (k * k);
        if e < best.0 {
            best = (e, d);
        }
    }
    best.1 * MSER_BATCH
}

/// The apparent and relative viscosity of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Viscosity {
    /// Apparent viscosity, Pa s.
    pub apparent: f64,
    /// Relative viscosity η_app / μ_f.
    pub relative: f64,
    /// Standard error of the relative viscosity.
    pub relative_stderr: f64,
    /// Start of the averaging window, s.
    pub window_start: f64,
    /// Samples in the window.
    pub samples: usize,
}

/// Viscosity from the wall-stress series `tau` (Pa) sampled at `time` (s),
/// averaged from `window_start`, at shear rate `rate` (1/s), for a fluid of
/// viscosity `mu` (Pa s). `None` without shear or without samples.
pub fn viscosity(
    time: &[f64],
    tau: &[f64],
    window_start: f64,
    rate: f64,
    mu: f64,
) -> Option<Viscosity> {
    if rate <= 0.0 {
        return None;
    }
    let window: Vec<f64> = time
        .iter()
        .zip(tau)
        .filter(|(t, _)| **t >= window_start)
        .map(|(_, v)| *v)
        .collect();
    if window.is_empty() {
        return None;
    }
    let m = blocked_mean(&window);
    Some(Viscosity {
        apparent: m.mean / rate,
        relative: m.mean / rate / mu,
        relative_stderr: m.stderr / rate / mu,
        window_start,
        samples: m.samples,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// For independent samples the blocked error equals σ/√n at the first
    /// level; here a constant-plus-alternating series has a known mean and a
    /// zero error once pairs are averaged, and the max over levels keeps the
    /// first level's value 1/√(n)·σ.
    /// The mean and the sample standard deviation (n - 1) of the finite values.
    #[test]
    fn mean_and_spread_skip_what_is_not_finite() {
        let (m, s) = mean_spread([1.0, 2.0, f64::NAN, 3.0].into_iter());
        assert_eq!((m, s), (2.0, 1.0));
        assert!(mean_spread([4.0].into_iter()).1.is_nan());
        assert!(mean_spread(std::iter::empty()).0.is_nan());
    }

    #[test]
    fn blocked_error_of_known_series() {
        let x: Vec<f64> = (0..64)
            .map(|i| 1.0 + if i % 2 == 0 { 0.5 } else { -0.5 })
            .collect();
        let m = blocked_mean(&x);
        assert!((m.mean - 1.0).abs() < 1e-15);
        let sigma = (64.0 * 0.25 / 63.0f64).sqrt();
        assert!((m.stderr - sigma / 8.0).abs() < 1e-12, "{}", m.stderr);
    }

    /// A strongly correlated series (long plateaus) must give a larger error
    /// than the naive σ/√n.
    #[test]
    fn correlation_raises_the_error() {
        let x: Vec<f64> = (0..256)
            .map(|i| if (i / 32) % 2 == 0 { 1.0 } else { 0.0 })
            .collect();
        let m = blocked_mean(&x);
        let naive = (x.iter().map(|v| (v - 0.5) * (v - 0.5)).sum::<f64>() / 255.0 / 256.0).sqrt();
        assert!(m.stderr > 3.0 * naive, "{} vs {}", m.stderr, naive);
    }

    /// An exponential start-up (time constant 20 samples) on a noisy plateau: MSER cuts
    /// where the remaining bias is below the noise, a few time constants in, and keeps a
    /// stationary series whole.
    #[test]
    fn mser_cuts_the_startup_transient() {
        let mut state = 12345u64;
        let mut noise = || {
            // xorshift: deterministic noise of amplitude 0.01
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            0.02 * ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5)
        };
        let x: Vec<f64> = (0..1000)
            .map(|i| 1.0 + 2.0 * (-(i as f64) / 20.0).exp() + noise())
            .collect();
        let d = mser_truncation(&x);
        assert!((60..=200).contains(&d), "truncation {d}");
        let flat: Vec<f64> = (0..1000).map(|_| 1.0 + noise()).collect();
        assert!(mser_truncation(&flat) <= 100, "{}", mser_truncation(&flat));
        assert_eq!(mser_truncation(&[1.0; 7]), 0);
    }

    #[test]
    fn newtonian_fluid_gives_relative_viscosity_one() {
        let mu = 21e-3;
        let rate = 1e5;
        let t: Vec<f64> = (0..100).map(|i| i as f64 * 1e-7).collect();
        let tau = vec![mu * rate; 100];
        // window from t = 4.95e-6 s: samples 50..99 (avoids 50 * 1e-7 rounding below 5e-6)
        let v = viscosity(&t, &tau, 4.95e-6, rate, mu).unwrap();
        assert!((v.relative - 1.0).abs() < 1e-12);
        assert_eq!(v.samples, 50);
        assert!(viscosity(&t, &tau, 1.0, rate, mu).is_none());
        assert!(viscosity(&t, &tau, 0.0, 0.0, mu).is_none());
    }
}
