//! How every table, report and figure label prints a number: a fixed number of
//! significant digits, scientific notation outside [1e-3, 1e5) (with three significant
//! digits there), trailing zeros of the fraction trimmed, never "-0", and NaN and the
//! infinities spelled out.

/// `v` with `digits` significant digits (1 ≤ digits ≤ 17) in [1e-3, 1e5), scientific
/// with three significant digits outside it; NaN prints as "NaN".
pub fn significant(v: f64, digits: u32) -> String {
    if v.is_nan() {
        return "NaN".into();
    }
    if v.is_infinite() {
        return if v > 0.0 { "inf" } else { "-inf" }.into();
    }
    // trailing zeros of the fraction say nothing: 13.30 → 13.3, 2.000 → 2
    let trim = |t: &str| {
        if t.contains('.') {
            t.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            t.to_string()
        }
    };
    let a = v.abs();
    let s = if a == 0.0 {
        "0".to_string()
    } else if (1e-3..1e5).contains(&a) {
        let decimals = (digits.clamp(1, 17) as i32 - 1 - a.log10().floor() as i32).max(0) as usize;
        trim(&format!("{v:.decimals$}"))
    } else {
        let t = format!("{v:.2e}");
        let (m, e) = t.split_once('e').unwrap_or((&t, "0"));
        format!("{}e{e}", trim(m))
    };
    match s.strip_prefix('-') {
        Some(rest) if rest.parse::<f64>() == Ok(0.0) => rest.to_string(),
        _ => s,
    }
}

/// `v` with three significant digits: the console tables and figure labels.
pub fn sig3(v: f64) -> String {
    significant(v, 3)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn digits_trimming_signs_and_specials() {
        assert_eq!(sig3(1.23456), "1.23");
        assert_eq!(significant(1.23456, 4), "1.235");
        assert_eq!(sig3(13.30), "13.3");
        assert_eq!(sig3(2.0), "2");
        assert_eq!(sig3(12345.6), "12346");
        assert_eq!(sig3(3.1e-11), "3.1e-11");
        assert_eq!(sig3(-1.0e-9), "-1e-9");
        assert_eq!(sig3(-0.0001), "-1e-4");
        assert_eq!(sig3(-0.0004), "-4e-4");
        assert_eq!(significant(-0.00001, 4), "-1e-5");
        assert_eq!(sig3(-0.0), "0");
        assert_eq!(sig3(-0.0010001), "-0.001");
        assert_eq!(significant(-0.00100001, 2), "-0.001");
        assert_eq!(sig3(f64::NAN), "NaN");
        assert_eq!(sig3(f64::NEG_INFINITY), "-inf");
        assert_eq!(sig3(1.51234), "1.51");
        assert_eq!(sig3(13.26), "13.3");
        assert_eq!(sig3(529.4), "529");
        assert_eq!(sig3(28045.4), "28045");
        assert_eq!(sig3(0.0065321), "0.00653");
        assert_eq!(sig3(5.5), "5.5");
        assert_eq!(sig3(0.073), "0.073");
        assert_eq!(sig3(2.0), "2");
        assert_eq!(sig3(2.7e-11), "2.7e-11");
        assert_eq!(sig3(1.234e-7), "1.23e-7");
        assert_eq!(sig3(1e-20), "1e-20");
        assert_eq!(sig3(-0.0), "0");
        assert_eq!(sig3(-0.0004), "-4e-4");
        assert_eq!(sig3(f64::NAN), "NaN");
        assert_eq!(sig3(f64::INFINITY), "inf");
    }
}
