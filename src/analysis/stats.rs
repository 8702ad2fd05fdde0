//! Binomial statistics of a Monte Carlo campaign: the Clopper-Pearson ("exact") interval on the
//! contact probability and the order-statistics success statement engineers quote.
//!
//! With `k` contacts in `n` runs, the Clopper-Pearson bounds are Beta quantiles:
//! lower = B(a/2; k, n-k+1), upper = B(1-a/2; k+1, n-k) for a two-sided confidence 1-a (lower
//! 0 when k = 0, upper 1 when k = n). The success statement is the one-sided version: the
//! success probability demonstrated at confidence C is 1 - B(C; k+1, n-k); with no contact this
//! is exactly (1 - C)^(1/n) (e.g. 1,705 runs with no contact: 0.1^(1/1705) = 99.865 % at 90 %).

use serde::Serialize;
use statrs::function::beta::inv_beta_reg;

/// The two-sided Clopper-Pearson interval for a binomial proportion, `(lower, upper)`.
pub fn clopper_pearson(k: u64, n: u64, confidence: f64) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let alpha = 1.0 - confidence;
    let (k_f, n_f) = (k as f64, n as f64);
    let lower = if k == 0 {
        0.0
    } else {
        inv_beta_reg(k_f, n_f - k_f + 1.0, alpha / 2.0)
    };
    let upper = if k >= n {
        1.0
    } else {
        inv_beta_reg(k_f + 1.0, n_f - k_f, 1.0 - alpha / 2.0)
    };
    (lower, upper)
}

/// The one-sided Clopper-Pearson upper bound on the failure probability at `confidence`.
pub fn upper_bound(k: u64, n: u64, confidence: f64) -> f64 {
    if n == 0 || k >= n {
        return 1.0;
    }
    if k == 0 {
        // Closed form: (1 - p)^n = 1 - C.
        return 1.0 - (1.0 - confidence).powf(1.0 / n as f64);
    }
    inv_beta_reg(k as f64 + 1.0, (n - k) as f64, confidence)
}

/// Runs needed, with no failure, to demonstrate `success` at `confidence`:
/// the smallest n with success^n <= 1 - confidence.
pub fn runs_needed(success: f64, confidence: f64) -> u64 {
    ((1.0 - confidence).ln() / success.ln()).ceil() as u64
}

/// The order-statistics statement for a campaign.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SuccessStatement {
    /// One-sided confidence level.
    pub confidence: f64,
    /// Success probability demonstrated at that confidence (1 - the one-sided upper bound).
    pub success_probability: f64,
    /// The sentence, e.g. "1705 runs with 0 contacts demonstrate 99.865 % success at 90 %
    /// confidence".
    pub statement: String,
}

/// The statement for `contacts` in `runs` at `confidence`.
pub fn success_statement(contacts: u64, runs: u64, confidence: f64) -> SuccessStatement {
    let success = 1.0 - upper_bound(contacts, runs, confidence);
    SuccessStatement {
        confidence,
        success_probability: success,
        statement: format!(
            "{runs} runs with {contacts} contact{} demonstrate {} % success at {} % confidence \
             (one-sided Clopper-Pearson{})",
            if contacts == 1 { "" } else { "s" },
            percent(success),
            percent(confidence),
            if contacts == 0 { ": (1 - C)^(1/N)" } else { "" }
        ),
    }
}

/// A probability as a percentage with the digits that matter (99.865, 90, 0.0123).
pub fn percent(p: f64) -> String {
    let v = 100.0 * p;
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn order_statistics_reproduce_the_engineers_rule() {
        // 1,705 runs with no contact: 99.865 % success at 90 % confidence.
        let s = success_statement(0, 1705, 0.90);
        assert!((s.success_probability - 0.998_65).abs() < 5e-6, "{s:?}");
        assert!(
            s.statement.contains("99.865 % success at 90 % confidence"),
            "{s:?}"
        );
        assert_eq!(runs_needed(0.998_65, 0.90), 1705);
        // The Beta quantile agrees with the closed form for k = 0.
        let beta = inv_beta_reg(1.0, 1705.0, 0.90);
        assert!((beta - upper_bound(0, 1705, 0.90)).abs() < 1e-12, "{beta}");
    }

    #[test]
    fn clopper_pearson_matches_published_values() {
        // Clopper & Pearson (1934) / standard tables: k = 0, n = 10, 95 %: (0, 0.3085).
        let (lo, hi) = clopper_pearson(0, 10, 0.95);
        assert_eq!(lo, 0.0);
        assert!((hi - 0.308_5).abs() < 1e-4, "{hi}");
        // k = 5, n = 10, 95 %: (0.1871, 0.8129).
        let (lo, hi) = clopper_pearson(5, 10, 0.95);
        assert!(
            (lo - 0.187_1).abs() < 1e-4 && (hi - 0.812_9).abs() < 1e-4,
            "{lo} {hi}"
        );
        // The one-sided bound at k = n - 1 is finite and below 1; at k = n it is 1.
        assert!(upper_bound(9, 10, 0.9) < 1.0);
        assert_eq!(upper_bound(10, 10, 0.9), 1.0);
    }
}
