//! The spectral filters `g_s(λ)` of the point-signature families, as
//! values per eigenvalue: what the landmark-localised descriptors
//! `L_{l,s}(x) = Σ_k g_s(λ_k) φ_k(x_l) φ_k(x)` need.
//!
//! The scales come from one spectrum (`scale_evals`, e.g. the source
//! mesh's) and the filters are evaluated on another (`evals`), so that the
//! two meshes of a map use the same scales. Each filter is normalised to
//! `Σ_k g_s(λ_k) = 1`, the convention of the scaled signatures
//! ([`crate::hks`], [`crate::wks`], [`crate::mks`]).

use crate::MapsError;
use crate::descriptor_spec::DescriptorParams;
use crate::descriptors::{
    Family, hks_default_times, mks_default_lengthscales, wks_default_energies,
};

/// Eigenvalues `≤ WKS_ZERO · λ_K` get a zero WKS filter (the zero modes), as in [`crate::wks_at`].
const WKS_ZERO: f64 = 1e-8;

/// `filters[s][k] = g_s(λ_k)` for `n_scales` scales of `family` chosen from
/// `scale_evals` (the default scales of the family; MKS honours
/// `params.nu`, `min_l`, `max_l`), evaluated at `evals`. Errors: a
/// non-spectral family, a degenerate spectrum, `n_scales = 0`, a filter
/// that vanishes on every eigenvalue.
pub fn spectral_filters(
    family: Family,
    scale_evals: &[f64],
    evals: &[f64],
    n_scales: usize,
    params: &DescriptorParams,
) -> Result<Vec<Vec<f64>>, MapsError> {
    if evals.iter().any(|l| !l.is_finite()) {
        return Err(MapsError::NonFinite("eigenvalues"));
    }
    let raw: Vec<Vec<f64>> = match family {
        Family::Hks => hks_default_times(scale_evals, n_scales)?
            .into_iter()
            .map(|t| evals.iter().map(|l| (-t * l.abs()).exp()).collect())
            .collect(),
        Family::Wks => {
            let (energies, sigma) = wks_default_energies(scale_evals, n_scales)?;
            let lk = evals.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            energies
                .into_iter()
                .map(|e| {
                    evals
                        .iter()
                        .map(|l| {
                            let l = l.abs();
                            if l <= WKS_ZERO * lk {
                                0.0
                            } else {
                                let d = e - l.ln();
                                (-d * d / (2.0 * sigma * sigma)).exp()
                            }
                        })
                        .collect()
                })
                .collect()
        }
        Family::Mks => {
            let (lo, hi) = match (params.min_l, params.max_l) {
                (Some(a), Some(b)) => (a, b),
                _ => {
                    let (a, b) = mks_default_lengthscales(scale_evals, params.nu)?;
                    (params.min_l.unwrap_or(a), params.max_l.unwrap_or(b))
                }
            };
            if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo <= hi) {
                return Err(MapsError::BadParameter {
                    name: "min_l",
                    value: format!("{lo} (max_l {hi})"),
                    reason: "lengthscales must be finite, > 0 and min_l ≤ max_l",
                });
            }
            let nu = params.nu;
            (0..n_scales)
                .map(|s| {
                    let f = if n_scales == 1 {
                        0.0
                    } else {
                        s as f64 / (n_scales - 1) as f64
                    };
                    let l = lo * (hi / lo).powf(f);
                    let kappa2 = 2.0 * nu / (l * l);
                    evals
                        .iter()
                        .map(|lam| (-(nu + 1.0) * (kappa2 + lam.abs()).ln()).exp())
                        .collect()
                })
                .collect()
        }
        Family::Xyz | Family::Nrm => {
            return Err(MapsError::BadParameter {
                name: "landmark descriptor",
                value: family.name().into(),
                reason: "must be a spectral family (WKS, HKS or MKS)",
            });
        }
    };
    raw.into_iter()
        .map(|mut g| {
            let sum: f64 = g.iter().sum();
            if !(sum.is_finite() && sum > 0.0) {
                return Err(MapsError::ZeroEnergy(family));
            }
            g.iter_mut().for_each(|x| *x /= sum);
            Ok(g)
        })
        .collect()
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn filters_are_normalised_and_follow_their_kernels() {
        let evals: Vec<f64> = (0..40).map(|k| k as f64 * 0.5).collect();
        let p = DescriptorParams::default();
        for fam in [Family::Hks, Family::Wks, Family::Mks] {
            let f = spectral_filters(fam, &evals, &evals, 7, &p).unwrap();
            assert_eq!(f.len(), 7);
            for g in &f {
                assert_eq!(g.len(), 40);
                assert!((g.iter().sum::<f64>() - 1.0).abs() < 1e-12);
                assert!(g.iter().all(|x| *x >= 0.0));
            }
        }
        // HKS and MKS decay with λ; WKS skips the zero mode and peaks inside.
        let h = &spectral_filters(Family::Hks, &evals, &evals, 3, &p).unwrap()[1];
        assert!(h.windows(2).all(|w| w[0] >= w[1]));
        let w = &spectral_filters(Family::Wks, &evals, &evals, 5, &p).unwrap()[2];
        assert_eq!(w[0], 0.0);
        assert!(spectral_filters(Family::Xyz, &evals, &evals, 3, &p).is_err());
        // The scales come from the first spectrum: the same scale evaluated on
        // a scaled spectrum differs.
        let doubled: Vec<f64> = evals.iter().map(|l| 2.0 * l).collect();
        let a = spectral_filters(Family::Hks, &evals, &doubled, 3, &p).unwrap();
        let b = spectral_filters(Family::Hks, &doubled, &doubled, 3, &p).unwrap();
        assert!((a[1][5] - b[1][5]).abs() > 1e-6);
    }
}
