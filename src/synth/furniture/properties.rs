//! Java `.properties` files, the format of Sweet Home 3D's furniture and texture catalogues.
//!
//! The grammar is `java.util.Properties.load`'s:
//! - the file is ISO-8859-1 (every byte is the code point of the same value; [`latin1`]);
//! - a *natural line* ends at `\n`, `\r` or `\r\n`; a natural line ending in an odd number of
//!   backslashes continues on the next one, whose leading white space is dropped;
//! - a line whose first non-blank character is `#` or `!` is a comment, a blank line is skipped;
//! - the key runs to the first unescaped `=`, `:` or white space; white space, at most one `=`
//!   or `:`, and white space again separate it from the value, which runs to the line's end;
//! - in keys and values `\t`, `\n`, `\r`, `\f` are control characters, `\uXXXX` is a UTF-16
//!   code unit (surrogate pairs combine), and a backslash before any other character is
//!   that character (`\:`, `\=`, `\ `, `\\`, `\#`).
//!
//! Unlike Java, a malformed `\u` escape is an error naming the line rather than an exception,
//! and a lone surrogate becomes U+FFFD.

/// A malformed line.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("line {line}: {reason}")]
pub struct PropertiesError {
    /// 1-based number of the natural line where the logical line starts.
    pub line: usize,
    /// What is wrong.
    pub reason: String,
}

/// Decodes ISO-8859-1 bytes.
pub fn latin1(bytes: &[u8]) -> String {
    bytes.iter().map(|&b| char::from(b)).collect()
}

/// Parses properties text into `(key, value)` pairs in file order (a later duplicate key is
/// kept beside the earlier one; [`last`] picks the one Java would keep).
pub fn parse(text: &str) -> Result<Vec<(String, String)>, PropertiesError> {
    let mut out = Vec::new();
    let mut lines = NaturalLines::new(text);
    while let Some((number, first)) = lines.next() {
        let trimmed = first.trim_start_matches([' ', '\t', '\u{c}']);
        if trimmed.is_empty() || trimmed.starts_with('#') || trimmed.starts_with('!') {
            continue;
        }
        // Join continuations: a line ending in an odd number of backslashes loses that
        // backslash and continues with the next line, less its leading white space.
        let mut logical = String::from(trimmed);
        while ends_with_odd_backslashes(&logical) {
            logical.pop();
            match lines.next() {
                Some((_, next)) => logical.push_str(next.trim_start_matches([' ', '\t', '\u{c}'])),
                None => break,
            }
        }
        out.push(split_key_value(&logical).map_err(|reason| PropertiesError { line: number, reason })?);
    }
    Ok(out)
}

/// The value of the last occurrence of `key`, as `Properties.getProperty` returns it.
pub fn last<'a>(pairs: &'a [(String, String)], key: &str) -> Option<&'a str> {
    pairs.iter().rev().find(|(k, _)| k == key).map(|(_, v)| v.as_str())
}

fn ends_with_odd_backslashes(s: &str) -> bool {
    s.bytes().rev().take_while(|&b| b == b'\\').count() % 2 == 1
}

/// Natural lines with their 1-based numbers.
struct NaturalLines<'a> {
    rest: &'a str,
    number: usize,
}

impl<'a> NaturalLines<'a> {
    fn new(text: &'a str) -> Self {
        Self { rest: text, number: 0 }
    }

    fn next(&mut self) -> Option<(usize, &'a str)> {
        if self.rest.is_empty() {
            return None;
        }
        self.number += 1;
        let end = self.rest.find(['\n', '\r']).unwrap_or(self.rest.len());
        let line = &self.rest[..end];
        let mut after = &self.rest[end..];
        if after.starts_with("\r\n") {
            after = &after[2..];
        } else if !after.is_empty() {
            after = &after[1..];
        }
        self.rest = after;
        Some((self.number, line))
    }
}

fn split_key_value(line: &str) -> Result<(String, String), String> {
    // The key ends at the first unescaped separator; an escape hides the character after it.
    let bytes = line.as_bytes();
    let mut i = 0;
    while i < bytes.len() {
        match bytes[i] {
            b'\\' => i += 2,
            b'=' | b':' | b' ' | b'\t' | b'\x0c' => break,
            _ => i += 1,
        }
    }
    let i = i.min(bytes.len());
    let key = &line[..i];
    let mut rest = line[i..].trim_start_matches([' ', '\t', '\u{c}']);
    if let Some(r) = rest.strip_prefix(['=', ':']) {
        rest = r.trim_start_matches([' ', '\t', '\u{c}']);
    }
    Ok((unescape(key)?, unescape(rest)?))
}

fn unescape(s: &str) -> Result<String, String> {
    let mut out = String::with_capacity(s.len());
    let mut units: Vec<u16> = Vec::new();
    let mut chars = s.chars();
    let flush = |units: &mut Vec<u16>, out: &mut String| {
        out.extend(char::decode_utf16(units.drain(..)).map(|c| c.unwrap_or(char::REPLACEMENT_CHARACTER)));
    };
    while let Some(c) = chars.next() {
        if c != '\\' {
            flush(&mut units, &mut out);
            out.push(c);
            continue;
        }
        let Some(e) = chars.next() else { break };
        if e == 'u' {
            let hex: String = chars.by_ref().take(4).collect();
            let unit = (hex.len() == 4 && hex.chars().all(|h| h.is_ascii_hexdigit()))
                .then(|| u16::from_str_radix(&hex, 16).ok())
                .flatten()
                .ok_or_else(|| format!("malformed \\uXXXX escape \"\\u{hex}\""))?;
            units.push(unit);
            continue;
        }
        flush(&mut units, &mut out);
        out.push(match e {
            't' => '\t',
            'n' => '\n',
            'r' => '\r',
            'f' => '\u{c}',
            other => other,
        });
    }
    flush(&mut units, &mut out);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kv(text: &str) -> Vec<(String, String)> {
        parse(text).unwrap()
    }

    #[test]
    fn separators_comments_and_blank_lines() {
        let p = kv("# comment\n  ! also a comment\n\na=1\nb : 2\nc 3\n  d\t=\t4  \ne=\nf\n");
        let want = [("a", "1"), ("b", "2"), ("c", "3"), ("d", "4  "), ("e", ""), ("f", "")];
        assert_eq!(p.len(), want.len());
        for ((k, v), (wk, wv)) in p.iter().zip(want) {
            assert_eq!((k.as_str(), v.as_str()), (wk, wv));
        }
    }

    #[test]
    fn continuations_join_lines_and_drop_leading_blanks() {
        let p = kv("name#1=Long \\\n     name \\\r\n\t here\nnext=x\r\nodd=a\\\\\nz=1");
        assert_eq!(last(&p, "name#1"), Some("Long name here"));
        // An even number of backslashes is an escaped backslash, not a continuation.
        assert_eq!(last(&p, "odd"), Some("a\\"));
        assert_eq!(last(&p, "next"), Some("x"));
        assert_eq!(last(&p, "z"), Some("1"));
        // A continuation at the end of the file ends the value.
        assert_eq!(last(&kv("k=v\\"), "k"), Some("v"));
    }

    #[test]
    fn escapes_in_keys_and_values() {
        let p = kv("a\\:b\\=c\\ d=x\\=y\\:z\nu=Bill 10\\u20ac \\u00e9\\t|\nemoji=\\uD83D\\uDE00\nq=\\q\\\\");
        assert_eq!(p[0].0, "a:b=c d");
        assert_eq!(p[0].1, "x=y:z");
        assert_eq!(last(&p, "u"), Some("Bill 10€ é\t|"));
        assert_eq!(last(&p, "emoji"), Some("😀"));
        assert_eq!(last(&p, "q"), Some("q\\"));
    }

    #[test]
    fn latin1_bytes_and_duplicates() {
        let text = latin1(b"name=Frame H\xf4i An\nname=second\n");
        let p = kv(&text);
        assert_eq!(p[0].1, "Frame Hôi An");
        assert_eq!(last(&p, "name"), Some("second"));
    }

    #[test]
    fn malformed_unicode_escape_names_the_line() {
        let e = parse("a=1\n\nb=\\u12G4\n").unwrap_err();
        assert_eq!(e.line, 3);
        assert!(e.to_string().contains("line 3"), "{e}");
    }
}
