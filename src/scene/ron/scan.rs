//! A byte scanner for RON text that steps over whitespace, comments and
//! the insides of strings, for the error locator.

pub fn is_ident(b: u8) -> bool {
    b.is_ascii_alphanumeric() || b == b'_'
}

/// Walks RON text byte by byte, stepping over whitespace, comments and the
/// insides of strings: what it yields is code.
pub struct Scanner<'a> {
    bytes: &'a [u8],
    pub pos: usize,
}

impl<'a> Scanner<'a> {
    pub fn new(text: &'a str, pos: usize) -> Self {
        Self {
            bytes: text.as_bytes(),
            pos,
        }
    }

    /// The next code byte and its position. A string is yielded as its
    /// opening quote only.
    pub fn next_code(&mut self) -> Option<(usize, u8)> {
        let b = self.bytes;
        while self.pos < b.len() {
            let i = self.pos;
            match b[i] {
                c if c.is_ascii_whitespace() => self.pos += 1,
                b'/' if b.get(i + 1) == Some(&b'/') => {
                    self.pos = b[i..]
                        .iter()
                        .position(|&c| c == b'\n')
                        .map_or(b.len(), |n| i + n + 1);
                }
                b'/' if b.get(i + 1) == Some(&b'*') => {
                    self.pos = b[i + 2..]
                        .windows(2)
                        .position(|w| w == b"*/")
                        .map_or(b.len(), |n| i + 2 + n + 2);
                }
                b'"' => {
                    let mut j = i + 1;
                    while j < b.len() && b[j] != b'"' {
                        j += if b[j] == b'\\' { 2 } else { 1 };
                    }
                    self.pos = j + 1;
                    return Some((i, b'"'));
                }
                c => {
                    self.pos += 1;
                    return Some((i, c));
                }
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn comments_and_strings_are_not_code() {
        let text = "a // b (\n/* c ) */ \"d ) \\\" e\" f";
        let code: Vec<u8> = {
            let mut s = Scanner::new(text, 0);
            std::iter::from_fn(|| s.next_code().map(|(_, b)| b)).collect()
        };
        // A string is its opening quote; the escaped quote does not end it.
        assert_eq!(code, b"a\"f");
        assert!(is_ident(b'_') && !is_ident(b':'));
    }
}
