//! Positions in source text for error messages.

/// The 1-based line and column of byte offset `at` of `src`, the column counted in characters
/// (`char`s, not bytes). An offset past the end is the end; an offset inside a multi-byte
/// character is that character's start. Used by every file reader of the workspace (system files,
/// robot files, claims files) to turn a parser's byte span into the `path:line:column` of its
/// errors.
///
/// # Examples
/// ```
/// use brunovsky_sym::line_col;
/// let src = "a = 1\nbé = x\n";
/// assert_eq!(line_col(src, 0), (1, 1));
/// assert_eq!(line_col(src, 6), (2, 1));
/// // 'é' is two bytes: the '=' after it is the 4th character of line 2
/// assert_eq!(line_col(src, 10), (2, 4));
/// assert_eq!(line_col(src, 1000), (3, 1));
/// ```
pub fn line_col(src: &str, at: usize) -> (usize, usize) {
    let at = at.min(src.len());
    let at = (0..=at).rev().find(|&i| src.is_char_boundary(i)).unwrap_or(0);
    let before = &src[..at];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, src[line_start..at].chars().count() + 1)
}

#[cfg(test)]
mod tests {
    use super::line_col;

    #[test]
    fn line_col_counts_from_one() {
        let s = "ab\ncd\n";
        assert_eq!(line_col(s, 0), (1, 1));
        assert_eq!(line_col(s, 1), (1, 2));
        assert_eq!(line_col(s, 3), (2, 1));
        assert_eq!(line_col(s, 6), (3, 1));
        // inside the two bytes of 'é': its start
        assert_eq!(line_col("é", 1), (1, 1));
        assert_eq!(line_col("", 5), (1, 1));
    }
}
