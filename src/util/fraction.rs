//! Fractions given on the command line (`--min-accuracy`, `--margin`): clap's value parser.

/// Parses a `FRACTION` flag (clap's value parser): a number from 0 to 1 (NaN, which would turn a
/// check off, is refused).
pub fn parse_fraction(text: &str) -> std::result::Result<f64, String> {
    let value: f64 = (text.trim().parse()).map_err(|_| format!("`{text}` is not a number"))?;
    if !(0.0..=1.0).contains(&value) {
        return Err(format!("{value} is not a fraction from 0 to 1"));
    }
    Ok(value)
}
