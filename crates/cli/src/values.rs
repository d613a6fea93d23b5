//! Value checks of the command-line options (decision 0024): every number a flag takes is
//! checked here, with a sentence that states the allowed range. The flags that take them also
//! accept a leading minus (`allow_negative_numbers`), so that `--max-cells -1` is answered with
//! the range, not with clap's "unexpected argument". Flags that set a configuration key
//! (`--agarose`, `--separation`, `--max-minutes`) only need a finite number here: the key's
//! declared range (`config/keys.rs`) refuses the rest with its own message.

/// A real number; `what` says what the flag is in the message.
fn real(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a number"))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("{s} is not a finite number"))
    }
}

/// An integer in [lo, hi], read wide so that a negative one gets the range, not a parse error.
fn integer(s: &str, lo: i128, hi: i128) -> Result<i128, String> {
    let v: i128 = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a whole number (it must lie in {lo}..={hi})"))?;
    if (lo..=hi).contains(&v) {
        Ok(v)
    } else if hi >= u32::MAX as i128 {
        Err(format!(
            "it must be a whole number of at least {lo} (got {v})"
        ))
    } else {
        Err(format!("it must lie in {lo}..={hi} (got {v})"))
    }
}

/// A finite number (the configuration's range checks it further).
pub fn finite(s: &str) -> Result<f64, String> {
    real(s)
}

/// A number above 0.
pub fn positive(s: &str) -> Result<f64, String> {
    let v = real(s)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(format!("it must be a positive number (got {v})"))
    }
}

/// A number of 0 or more.
pub fn non_negative(s: &str) -> Result<f64, String> {
    let v = real(s)?;
    if v >= 0.0 {
        Ok(v)
    } else {
        Err(format!("it must be zero or positive (got {v})"))
    }
}

/// A share in [0, 1].
pub fn fraction(s: &str) -> Result<f64, String> {
    let v = real(s)?;
    if (0.0..=1.0).contains(&v) {
        Ok(v)
    } else {
        Err(format!("it must lie in [0, 1] (got {v})"))
    }
}

/// The most a bright-field pixel may be (µm): a cell is 1.4 µm wide, so a coarser pixel sees
/// no colony.
pub const MAX_PIXEL_UM: f64 = 10.0;

/// A bright-field pixel size in (0, 10] µm.
pub fn pixel_size(s: &str) -> Result<f64, String> {
    let v = real(s)?;
    if v > 0.0 && v <= MAX_PIXEL_UM {
        Ok(v)
    } else {
        Err(format!(
            "a pixel size must lie in (0, {MAX_PIXEL_UM}] µm (got {v}); the program's frames use 0.2 µm"
        ))
    }
}

/// A count of at least 1 (threads, jobs, replicates, frames, …).
pub fn at_least_one(s: &str) -> Result<usize, String> {
    integer(s, 1, usize::MAX as i128).map(|v| v as usize)
}

/// A count of 0 or more.
pub fn count(s: &str) -> Result<usize, String> {
    integer(s, 0, usize::MAX as i128).map(|v| v as usize)
}

/// A count of at least 1 (64-bit).
pub fn at_least_one64(s: &str) -> Result<u64, String> {
    integer(s, 1, u64::MAX as i128).map(|v| v as u64)
}

/// A seed: any whole number in 0..=2^64 − 1.
pub fn seed(s: &str) -> Result<u64, String> {
    integer(s, 0, u64::MAX as i128).map(|v| v as u64)
}

/// Calibration grid points per parameter: 2 at least (one point is no grid), 64 at most.
pub fn grid(s: &str) -> Result<usize, String> {
    integer(s, 2, 64)
        .map(|v| v as usize)
        .map_err(|e| format!("{e}: a grid needs at least 2 points per parameter"))
}

/// A frame's side in pixels.
pub fn frame_side(s: &str) -> Result<u32, String> {
    integer(s, 16, 16384).map(|v| v as u32)
}

/// A grey level of a 16-bit frame.
pub fn grey_level(s: &str) -> Result<u16, String> {
    integer(s, 0, u16::MAX as i128).map(|v| v as u16)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn negative_and_degenerate_values_get_their_range() {
        assert!(pixel_size("0").unwrap_err().contains("(0, 10] µm"));
        assert!(pixel_size("-0.2").unwrap_err().contains("(0, 10] µm"));
        assert!(pixel_size("nan").unwrap_err().contains("finite"));
        assert_eq!(pixel_size("0.2"), Ok(0.2));
        assert!(at_least_one("-1").unwrap_err().contains("at least 1"));
        assert!(at_least_one("0").unwrap_err().contains("got 0"));
        assert!(grid("1").unwrap_err().contains("at least 2 points"));
        assert!(grid("0").unwrap_err().contains("at least 2 points"));
        assert_eq!(grid("4"), Ok(4));
        assert!(seed("-3").unwrap_err().contains("at least 0"));
        assert!(positive("inf").is_err());
        assert!(fraction("1.5").is_err());
        assert_eq!(non_negative("0"), Ok(0.0));
    }
}
