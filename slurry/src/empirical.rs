//! Empirical and theoretical relative viscosities η_r(φ) of suspensions of equal hard spheres,
//! the curves the paper compares its simulations with (section 4.1, Fig. 5).
//!
//! Each function takes the solid volume fraction φ (dimensionless) and returns η_r; beyond a
//! model's divergence it returns `f64::INFINITY`. Sources are cited per function; the values
//! are tested against `../shared/reference/relative_viscosity_models_table.csv`.

/// Einstein (1906, 1911, Ann. Phys.): η_r = 1 + 2.5 φ, the dilute limit.
pub fn einstein(phi: f64) -> f64 {
    1.0 + 2.5 * phi
}

/// Batchelor & Green (1972, J. Fluid Mech. 56, 401): η_r = 1 + 2.5 φ + 5.2 φ², simple shear
/// of non-Brownian spheres (the φ² coefficient is approximate).
pub fn batchelor_green(phi: f64) -> f64 {
    1.0 + 2.5 * phi + 5.2 * phi * phi
}

/// Mooney (1951, J. Colloid Sci. 6, 162): η_r = exp[2.5 φ / (1 − k φ)], `k` the
/// self-crowding factor (1.35 … 1.91).
pub fn mooney(phi: f64, k: f64) -> f64 {
    let d = 1.0 - k * phi;
    if d <= 0.0 {
        return f64::INFINITY;
    }
    (2.5 * phi / d).exp()
}

/// Thomas (1965, J. Colloid Sci. 20, 267): η_r = 1 + 2.5 φ + 10.05 φ² + A exp(B φ),
/// A = 0.00273, B = 16.6 (a fit to many data sets; note η_r(0) = 1.0027).
pub fn thomas(phi: f64) -> f64 {
    1.0 + 2.5 * phi + 10.05 * phi * phi + 0.00273 * (16.6 * phi).exp()
}

/// Mori & Ototake (1956, Kagaku Kogaku 20, 488), the paper's eq. (8):
/// η_r = 1 + 3 φ / (1 − φ/φ_m), with φ_m = 0.52 (simple cubic packing) in the original and
/// 0.57 in the paper's modified form for random arrangements.
pub fn mori_ototake(phi: f64, phi_m: f64) -> f64 {
    let d = 1.0 - phi / phi_m;
    if d <= 0.0 {
        return f64::INFINITY;
    }
    1.0 + 3.0 * phi / d
}

/// Krieger & Dougherty (1959, Trans. Soc. Rheol. 3, 137): η_r = (1 − φ/φ_m)^(−\[η\] φ_m),
/// intrinsic viscosity \[η\] = 2.5.
pub fn krieger_dougherty(phi: f64, phi_m: f64) -> f64 {
    let d = 1.0 - phi / phi_m;
    if d <= 0.0 {
        return f64::INFINITY;
    }
    d.powf(-2.5 * phi_m)
}

/// Eilers (1941, Kolloid-Z. 97, 313): η_r = [1 + 1.25 φ / (1 − φ/φ_m)]².
pub fn eilers(phi: f64, phi_m: f64) -> f64 {
    let d = 1.0 - phi / phi_m;
    if d <= 0.0 {
        return f64::INFINITY;
    }
    let b = 1.0 + 1.25 * phi / d;
    b * b
}

/// Simha (1952, J. Appl. Phys. 23, 1020), cell model: η_r = 1 + 2.5 φ λ(α) with
/// α = (φ/φ_m)^(1/3) and
/// λ = 4 (1 − α⁷) / [4 (1 + α¹⁰) − 25 α³ (1 + α⁴) + 42 α⁵],
/// φ_m the volume fraction at which the cells close (Simha's f³). The form is quoted from
/// the secondary literature and is not in the reference table (unverified there); it has
/// the Einstein limit λ(0) = 1 and diverges as φ → φ_m, which the tests check. Not among
/// [`MODELS`]: its φ_m has no agreed value for these suspensions.
#[allow(dead_code)]
pub fn simha(phi: f64, phi_m: f64) -> f64 {
    let a = (phi / phi_m).cbrt();
    if a >= 1.0 {
        return f64::INFINITY;
    }
    let (a3, a5, a7) = (a.powi(3), a.powi(5), a.powi(7));
    let den = 4.0 * (1.0 + a.powi(10)) - 25.0 * a3 * (1.0 + a.powi(4)) + 42.0 * a5;
    if den <= 0.0 {
        return f64::INFINITY;
    }
    1.0 + 2.5 * phi * 4.0 * (1.0 - a7) / den
}

/// A named model with its parameter fixed, for tables and plots.
#[derive(Debug, Clone, Copy)]
pub struct Model {
    /// Label for plots and CSV headers.
    pub name: &'static str,
    /// η_r(φ).
    pub eval: fn(f64) -> f64,
}

/// The models the paper's Fig. 5 and our studies compare with, parameters as named.
pub const MODELS: &[Model] = &[
    Model {
        name: "Einstein",
        eval: einstein,
    },
    Model {
        name: "Batchelor-Green",
        eval: batchelor_green,
    },
    Model {
        name: "Mori-Ototake (0.52)",
        eval: |p| mori_ototake(p, 0.52),
    },
    Model {
        name: "Mori-Ototake (0.57, paper)",
        eval: |p| mori_ototake(p, 0.57),
    },
    Model {
        name: "Krieger-Dougherty (0.64)",
        eval: |p| krieger_dougherty(p, 0.64),
    },
    Model {
        name: "Eilers (0.64)",
        eval: |p| eilers(p, 0.64),
    },
    Model {
        name: "Mooney (k = 1.35)",
        eval: |p| mooney(p, 1.35),
    },
    Model {
        name: "Thomas",
        eval: thomas,
    },
];

#[cfg(test)]
mod tests {
    use super::*;

    /// The reference table, evaluated from the published formulas by a third party
    /// (`../shared/reference/relative_viscosity_models_table.csv`, copied to
    /// `slurry/tests/data/`), printed to 4 decimals:
    /// agreement to 6e-5 (half the last digit plus rounding) proves the same formula and
    /// parameters.
    #[test]
    fn models_match_the_reference_table() {
        // A verbatim copy of the shared reference file, kept with the tests.
        let text = include_str!("../tests/data/relative_viscosity_models_table.csv");
        let mut lines = text.lines().filter(|l| !l.starts_with('#'));
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
        type Curve = fn(f64) -> f64;
        let checks: [(&str, Curve); 10] = [
            ("Einstein_1906", einstein),
            ("BatchelorGreen1972_5.2", batchelor_green),
            ("KD_phim0.64_int2.5", |p| krieger_dougherty(p, 0.64)),
            ("KD_phim0.58_int2.5", |p| krieger_dougherty(p, 0.58)),
            ("Eilers_phim0.64", |p| eilers(p, 0.64)),
            ("Eilers_phim0.58", |p| eilers(p, 0.58)),
            ("Mooney_k1.35", |p| mooney(p, 1.35)),
            ("Mooney_k1.91", |p| mooney(p, 1.91)),
            ("Thomas1965", thomas),
            ("MoriOtotake1956_phim0.52", |p| mori_ototake(p, 0.52)),
        ];
        let mut compared = 0;
        for line in lines {
            let v: Vec<&str> = line.split(',').collect();
            let phi: f64 = v[0].parse().unwrap();
            for (name, f) in checks {
                let want = v[col(name)];
                let got = f(phi);
                if want == "inf" {
                    // The table prints "inf" past a divergence and also for huge finite
                    // values: Mooney k = 1.91 at φ = 0.5 is exp(27.8) = 1.2e12, since
                    // 1/k = 0.524 > 0.5.
                    assert!(got.is_infinite() || got > 1e9, "{name} at {phi}: {got}");
                } else {
                    let want: f64 = want.parse().unwrap();
                    assert!(
                        (got - want).abs() <= 6e-5 * want.max(1.0),
                        "{name} at phi = {phi}: {got} vs table {want}"
                    );
                }
                compared += 1;
            }
        }
        assert!(compared >= 100, "only {compared} values compared");
    }

    /// The paper's eq. (8) as printed, 1 + 3φ/(1 − φ/0.57), is the table's
    /// 1 + 3/(1/φ − 1/φ_m) rewritten; Simha reduces to Einstein when dilute and diverges at
    /// φ_m.
    #[test]
    fn limits() {
        for phi in [0.01, 0.1, 0.3] {
            let table_form = 1.0 + 3.0 / (1.0 / phi - 1.0 / 0.57);
            assert!((mori_ototake(phi, 0.57) - table_form).abs() < 1e-12);
        }
        let phi = 1e-6;
        assert!(((simha(phi, 0.6) - 1.0) / (2.5 * phi) - 1.0).abs() < 1e-3);
        assert!(simha(0.99 * 0.6, 0.6) > 50.0 * simha(0.3, 0.6));
        assert!(simha(0.6, 0.6).is_infinite());
        assert!(mori_ototake(0.57, 0.57).is_infinite());
    }
}
