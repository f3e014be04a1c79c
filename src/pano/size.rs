//! Image sizes written as `WIDTHxHEIGHT` (`2048x1024`), as the weights' metadata and the
//! command line spell them.

/// Why a size string is not a size.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SizeError {
    /// No `x` between the two numbers.
    #[error("size '{0}' must look like WIDTHxHEIGHT, e.g. 2048x1024")]
    Form(String),
    /// A side is not a whole number that fits in 32 bits.
    #[error("size '{text}': {message}")]
    Number {
        /// The whole size string.
        text: String,
        /// The parser's complaint about the side.
        message: String,
    },
    /// A side is zero.
    #[error("size '{0}' must be at least 1x1")]
    Empty(String),
}

/// Parses `WxH` (or `WXH`; spaces round the numbers allowed) into a size of at least 1×1.
///
/// ```
/// use cylstereo::pano::parse_size;
/// assert_eq!(parse_size("2048x1024"), Ok((2048, 1024)));
/// assert!(parse_size("2048").is_err());
/// ```
pub fn parse_size(s: &str) -> Result<(u32, u32), SizeError> {
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(|| SizeError::Form(s.to_owned()))?;
    let side =
        |v: &str| v.trim().parse::<u32>().map_err(|e| SizeError::Number { text: s.to_owned(), message: e.to_string() });
    let (w, h) = (side(w)?, side(h)?);
    if w == 0 || h == 0 {
        return Err(SizeError::Empty(s.to_owned()));
    }
    Ok((w, h))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_and_bad_ones_say_why() {
        assert_eq!(parse_size(" 512 X 256 "), Ok((512, 256)));
        assert_eq!(parse_size("512*256"), Err(SizeError::Form("512*256".into())));
        assert!(matches!(parse_size("512x-1"), Err(SizeError::Number { .. })));
        assert!(matches!(parse_size("99999999999x1"), Err(SizeError::Number { .. })));
        assert_eq!(parse_size("0x256"), Err(SizeError::Empty("0x256".into())));
        assert_eq!(parse_size("512x").unwrap_err().to_string(), "size '512x': cannot parse integer from empty string");
    }
}
