//! What `prism diff` prints: a table for people, JSON for machines.

use crate::metrics::{ChannelMetrics, Metrics, Thresholds};
use serde::Serialize;
use std::fmt::Write;

/// One comparison as reported.
#[derive(Clone, Debug, Serialize)]
pub struct DiffReport {
    /// The reference's name as given.
    pub reference: String,
    /// The compared image's name as given.
    pub test: String,
    /// Tolerance (levels) and the fraction needed to agree.
    pub min_within: f64,
    /// Whether the images agree.
    pub agree: bool,
    /// The numbers.
    #[serde(flatten)]
    pub metrics: Metrics,
    /// Why they differ, when a cause is known (see [`crate::attribute`]).
    pub attribution: Option<String>,
}

impl DiffReport {
    /// The report of `metrics` under `thresholds`.
    pub fn new(
        reference: &str,
        test: &str,
        metrics: Metrics,
        thresholds: Thresholds,
        attribution: Option<String>,
    ) -> DiffReport {
        DiffReport {
            reference: reference.to_string(),
            test: test.to_string(),
            min_within: thresholds.min_within,
            agree: metrics.agree(thresholds.min_within),
            metrics,
            attribution,
        }
    }

    /// The JSON text, one object.
    pub fn json(&self) -> String {
        // Serialising plain numbers, strings and options cannot fail.
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// The table people read:
    ///
    /// ```text
    /// a.png vs b.png: 64×48, tolerance 2 levels
    ///          within    mean  max   PSNR dB    SSIM
    /// R       99.967 %   0.012    3     62.10  0.9999
    /// ```
    pub fn text(&self) -> String {
        let m = &self.metrics;
        let mut out = String::new();
        let _ = writeln!(
            out,
            "{} vs {}: {}×{}, tolerance {} level{}",
            self.reference,
            self.test,
            m.width,
            m.height,
            m.tolerance,
            if m.tolerance == 1 { "" } else { "s" }
        );
        let _ = writeln!(
            out,
            "{:<5} {:>10} {:>8} {:>4} {:>9} {:>8}",
            "", "within", "mean", "max", "PSNR dB", "SSIM"
        );
        for (name, c) in m.channels.named() {
            out.push_str(&row(name, c));
        }
        out.push_str(&row("all", &m.overall));
        match m.flip {
            Some(f) => {
                let _ = writeln!(out, "FLIP  {f:.4}");
            }
            None => out.push_str("FLIP  not computed\n"),
        }
        let pixels = m.width as u64 * m.height as u64;
        let _ = writeln!(
            out,
            "{}: {} of {} pixels differ by more than {} (needs at least {} within)",
            if self.agree { "agree" } else { "differ" },
            m.differing_pixels,
            pixels,
            m.tolerance,
            percent(self.min_within)
        );
        if let Some(line) = &self.attribution {
            let _ = writeln!(out, "hint: {line}");
        }
        out
    }
}

fn row(name: &str, c: &ChannelMetrics) -> String {
    format!(
        "{:<5} {:>10} {:>8.3} {:>4} {:>9} {:>8.4}\n",
        name,
        percent(c.within),
        c.mean,
        c.max,
        psnr(c.psnr),
        c.ssim
    )
}

/// A fraction as a percentage with three decimals, rounded down so that
/// 1 pixel wrong in a million never prints as 100 %.
pub fn percent(f: f64) -> String {
    // The small addend undoes the binary representation of fractions such
    // as 0.995 (just below it), far below one pixel of any picture.
    format!("{:.3} %", (f * 100_000.0 + 1e-6).floor() / 1000.0)
}

/// PSNR to two decimals, `inf` for identical pictures.
pub fn psnr(db: f64) -> String {
    if db.is_finite() {
        format!("{db:.2}")
    } else {
        "inf".into()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::compare;
    use crate::picture::Picture;

    #[test]
    fn text_and_json_of_a_single_bad_pixel() {
        let a = Picture::from_rgb8(10, 10, vec![100; 300]).unwrap();
        let mut b = a.clone();
        b.rgb8[0] = 200;
        let m = compare(&a, &b, 2).unwrap().metrics;
        let r = DiffReport::new("a.png", "b.png", m, Thresholds::default(), None);
        let t = r.text();
        // Red SSIM by hand (one window over the 10×10 picture): means 100
        // and 101, variances 0 and 99, covariance 0: 20206.5025 / 20207.5025
        // × 58.5225 / 157.5225 = 0.3715.
        assert!(
            t.starts_with("a.png vs b.png: 10×10, tolerance 2 levels\n"),
            "{t}"
        );
        assert!(
            t.contains("\nR       99.000 %    1.000  100     28.13   0.3715\n"),
            "{t}"
        );
        assert!(
            t.contains("\nG      100.000 %    0.000    0       inf   1.0000\n"),
            "{t}"
        );
        assert!(
            t.contains(
                "differ: 1 of 100 pixels differ by more than 2 (needs at least 99.500 % within)"
            ),
            "{t}"
        );
        let j: serde_json::Value = serde_json::from_str(&r.json()).unwrap();
        assert_eq!(j["agree"], false);
        assert_eq!(j["channels"]["r"]["max"], 100);
        assert_eq!(j["channels"]["g"]["psnr_db"], serde_json::Value::Null);
        assert_eq!(j["overall"]["within"], 0.99);
        assert_eq!(j["differing_pixels"], 1);
        assert_eq!(j["tolerance"], 2);
    }

    #[test]
    fn percentages_round_down() {
        assert_eq!(percent(1.0), "100.000 %");
        assert_eq!(percent(0.999_999), "99.999 %");
        assert_eq!(percent(0.995), "99.500 %");
    }
}
