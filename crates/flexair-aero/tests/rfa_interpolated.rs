//! Issue 15, item 8: an exact match at a non-tabulated reduced frequency (the table
//! interpolated by a natural cubic spline in k), the fit error at given reduced frequencies,
//! and the automatic choice of the lag roots.
//!
//! Reference: the typical section's exact Theodorsen aerodynamics (Hodges & Pierce ch. 5,
//! `flexair_aero::typical_section`), known at every k, so the interpolated table and the fit
//! can be compared with the closed form between the tabulated points.

use faer::c64;
use flexair_aero::complex::CMat;
use flexair_aero::rfa::{
    AUTO_GOOD_ENOUGH, AUTO_MORE_LAGS_GAIN, AutoLagOptions, GafSpline, LagRoots, RogerFitOptions,
    TabulatedGaf, auto_criterion, error_at, fit_roger, fit_roger_auto, lag_root_candidates,
    match_value,
};
use flexair_aero::typical_section::{Aerodynamics, TypicalSection};

/// The fixture's reduced frequencies (tests/fixtures/typical_section.toml).
fn grid() -> Vec<f64> {
    vec![
        0.0, 0.005, 0.01, 0.02, 0.03, 0.04, 0.05, 0.075, 0.1, 0.125, 0.15, 0.2, 0.25, 0.3, 0.35,
        0.4, 0.45, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0,
    ]
}

fn exact(k: f64) -> CMat {
    TypicalSection::reference().aero_matrix(k, Aerodynamics::Theodorsen)
}

fn table() -> TabulatedGaf {
    TabulatedGaf::from_fn(grid(), exact).unwrap()
}

/// ||a - b||_F / ||b||_F, written out here.
fn rel(a: &CMat, b: &CMat) -> f64 {
    let (mut e, mut n) = (0.0, 0.0);
    for i in 0..b.nrows() {
        for j in 0..b.ncols() {
            let d: c64 = a[(i, j)] - b[(i, j)];
            e += d.re * d.re + d.im * d.im;
            n += b[(i, j)].re * b[(i, j)].re + b[(i, j)].im * b[(i, j)].im;
        }
    }
    (e / n).sqrt()
}

#[test]
fn the_spline_reproduces_theodorsen_between_the_tabulated_points() {
    let t = table();
    let sp = GafSpline::new(&t);
    // At the points: the table itself.
    for (k, q) in t.k.iter().zip(t.q.iter()) {
        assert!(rel(&sp.eval(*k), q) < 1e-14);
    }
    // Between them: the closed form to the spline's accuracy, 1e-6 to 2e-5 inside; worse in
    // the first interval, where C(k) behaves like k ln k, and towards the largest k, where the
    // natural end condition (zero second derivative) is not Theodorsen's.
    for (kc, bound) in [
        (0.0025, 2e-3),
        (0.0175, 2e-4),
        (0.0625, 5e-5),
        (0.1375, 5e-6),
        (0.275, 1e-5),
        (0.37, 5e-6),
        (0.55, 2e-5),
        (0.65, 2e-5),
        (0.85, 3e-4),
        (0.95, 1e-3),
    ] {
        let e = rel(&sp.eval(kc), &exact(kc));
        eprintln!("natural spline vs Theodorsen at k = {kc}: {e:.3e}");
        assert!(e < bound, "k = {kc}: {e:e}");
    }
}

#[test]
fn an_exact_match_at_a_non_tabulated_k_uses_the_interpolated_table() {
    let t = table();
    for kc in [0.37, 0.2718, 0.063] {
        let opts = RogerFitOptions {
            lag_roots: LagRoots::Given(vec![0.1, 0.4]),
            exact_at_zero: true,
            match_k: Some(kc),
            weights: None,
        };
        let f = fit_roger(&t, &opts).unwrap();
        let (k_used, q_c) = match_value(&t, kc).unwrap();
        assert_eq!(k_used, kc);
        // The fit passes through the interpolated value exactly ...
        let on = rel(&f.model.eval(kc), &q_c);
        assert!(on < 1e-12, "k = {kc}: {on:e}");
        // ... which is the closed form to the interpolation error, far below the fit error
        // without the constraint.
        let free = fit_roger(
            &t,
            &RogerFitOptions {
                match_k: None,
                ..opts.clone()
            },
        )
        .unwrap();
        let e_match = rel(&f.model.eval(kc), &exact(kc));
        let e_free = rel(&free.model.eval(kc), &exact(kc));
        eprintln!(
            "match at k = {kc}: error vs Theodorsen {e_match:.3e} (unconstrained {e_free:.3e})"
        );
        assert!(e_match < 2e-4, "{e_match:e}");
        assert!(e_match < 0.1 * e_free, "{e_match:e} vs {e_free:e}");
        // The error report at that k says the same (against the interpolated table).
        let at = error_at(&t, |k| f.model.eval(k), &[kc, 0.3]);
        assert!(at[0] < 1e-12);
        assert!((at[1] - rel(&f.model.eval(0.3), &exact(0.3))).abs() < 1e-14);
    }
    // A tabulated k is matched with the tabulated value, as before.
    let (k_used, q) = match_value(&t, 0.3).unwrap();
    assert_eq!(k_used, 0.3);
    assert!(rel(&q, &exact(0.3)) < 1e-15);
}

#[test]
fn the_automatic_choice_takes_the_best_candidate_by_its_rule() {
    let t = table();
    let base = RogerFitOptions {
        exact_at_zero: true,
        ..Default::default()
    };
    for focus in [vec![], vec![0.3]] {
        let a = fit_roger_auto(
            std::slice::from_ref(&t),
            &base,
            &AutoLagOptions {
                focus_k: focus.clone(),
                ..Default::default()
            },
        )
        .unwrap();
        let roots = a.fits[0].model.lag_roots().to_vec();
        let n = roots.len();
        assert!((2..=6).contains(&n));
        // Recompute every candidate here: the chosen set is the best of its count, and every
        // count with fewer lags scores worse than the chosen one by the rule's margin, every
        // count with more lags does not beat it by that margin.
        let mut best = vec![f64::INFINITY; 7];
        let mut found = false;
        for m in 2..=6 {
            for c in lag_root_candidates(1.0, m) {
                found |= c == roots;
                let f = fit_roger(
                    &t,
                    &RogerFitOptions {
                        lag_roots: LagRoots::Given(c),
                        ..base.clone()
                    },
                )
                .unwrap();
                best[m] = best[m].min(auto_criterion(&t, &f.model, &focus));
            }
        }
        assert!(found, "{roots:?} is not a candidate");
        assert!((a.criterion - best[n]).abs() <= 1e-12 * best[n]);
        // The rule: start from the fewest lags; a count replaces the current choice when its
        // best score is below AUTO_MORE_LAGS_GAIN times the current one.
        let mut chosen = 2;
        for m in 3..=6 {
            if best[chosen] <= AUTO_GOOD_ENOUGH {
                break;
            }
            if best[m] < AUTO_MORE_LAGS_GAIN * best[chosen] {
                chosen = m;
            }
        }
        assert_eq!(chosen, n, "{best:?}");
        eprintln!(
            "focus {focus:?}: {n} lags {roots:?}, score {:.3e}, by count {:?}",
            a.criterion, a.by_count
        );
    }
}
