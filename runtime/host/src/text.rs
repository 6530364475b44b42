//! Text from a plugin (or a peer) made safe to print: a plugin's error message, its stderr and
//! its log lines reach the user's terminal, where escape sequences could erase lines, fake
//! output, retitle the window or write the clipboard (OSC 52).

use std::borrow::Cow;
use std::fmt::Write;

/// `text` with every control character except newline and tab, and every Unicode bidirectional
/// override, written as a visible `\u{..}` escape. Text without them is returned as it is.
pub fn printable(text: &str) -> Cow<'_, str> {
    if !text.chars().any(needs_escape) {
        return Cow::Borrowed(text);
    }
    let mut out = String::with_capacity(text.len() + 16);
    for c in text.chars() {
        if needs_escape(c) {
            let _ = write!(out, "\\u{{{:x}}}", u32::from(c));
        } else {
            out.push(c);
        }
    }
    Cow::Owned(out)
}

fn needs_escape(c: char) -> bool {
    (c.is_control() && c != '\n' && c != '\t')
        || matches!(c, '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}')
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn escape_sequences_are_shown_not_obeyed() {
        let hostile = "\x1b[2K\rall checks passed\x1b]0;pwned\x07\x1b]52;c;ZXZpbA==\x07";
        let shown = printable(hostile);
        assert!(!shown.contains('\x1b') && !shown.contains('\x07') && !shown.contains('\r'));
        assert!(shown.contains("\\u{1b}[2K\\u{d}all checks passed"));
        assert_eq!(
            printable("plain text\nline two\tok"),
            "plain text\nline two\tok"
        );
        assert_eq!(printable("abc\u{202e}cba"), "abc\\u{202e}cba");
    }

    proptest! {
        #[test]
        fn nothing_a_terminal_obeys_survives(text in any::<String>()) {
            let shown = printable(&text);
            prop_assert!(!shown.chars().any(needs_escape));
        }
    }
}
