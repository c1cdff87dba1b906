//! File text as the parsers read it and show it back: a UTF-8 byte-order mark dropped and
//! old Mac (CR-only) line ends read as line ends on the way in; on the way out, in error
//! messages, control characters escaped and long tokens cut, so an error stays one short line
//! whatever the file holds.

use std::borrow::Cow;

/// `text` without a leading byte-order mark, with CR-only line ends made `\n` (a file with
/// CRs and no LF at all; CRLF is left to `str::lines`).
pub(crate) fn plain_text(text: &str) -> Cow<'_, str> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    if text.contains('\r') && !text.contains('\n') {
        Cow::Owned(text.replace('\r', "\n"))
    } else {
        Cow::Borrowed(text)
    }
}

/// The longest run of non-space characters an error message shows whole.
const LONGEST_TOKEN: usize = 60;

/// The longest cause (characters) before it is cut: with the `FILE:LINE: ` before it, a
/// message stays under 300 characters for any path up to 80.
const LONGEST_MESSAGE: usize = 200;

/// `cause` fit for one line: control characters escaped (`\u{0}`), every run of non-space
/// characters longer than 60 cut (`… (4,000,000 more characters)`), and the whole cut at 200
/// characters.
pub(crate) fn one_line(cause: &str) -> String {
    let mut out = String::with_capacity(cause.len().min(LONGEST_MESSAGE + 40));
    let mut run = 0usize;
    let mut chars = cause.chars().peekable();
    while let Some(c) = chars.next() {
        if out.chars().count() >= LONGEST_MESSAGE {
            let rest = 1 + chars.count();
            out.push_str(&format!("… ({} more characters)", thousands(rest)));
            break;
        }
        if c == ' ' || (c.is_whitespace() && !c.is_control()) {
            run = 0;
            out.push(c);
            continue;
        }
        run += 1;
        if run > LONGEST_TOKEN {
            let mut skipped = 1;
            while chars
                .peek()
                .is_some_and(|c| *c != ' ' && !c.is_whitespace())
            {
                chars.next();
                skipped += 1;
            }
            out.push_str(&format!("… ({} more characters)", thousands(skipped)));
            run = 0;
            continue;
        }
        if c.is_control() {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out
}

/// `n` with thousands separators (4,000,000).
fn thousands(n: usize) -> String {
    let digits = n.to_string();
    let mut out = String::new();
    for (i, d) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(d);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn byte_order_marks_and_cr_only_line_ends_are_plain_text() {
        assert_eq!(plain_text("\u{feff}a\nb"), "a\nb");
        assert_eq!(plain_text("a\rb\r"), "a\nb\n");
        assert_eq!(plain_text("a\r\nb"), "a\r\nb");
    }

    #[test]
    fn messages_stay_one_short_line() {
        let token = "x".repeat(4_000_000);
        let m = one_line(&format!("unknown bone `{token}` here"));
        assert!(m.starts_with("unknown bone `xxxx"), "{m}");
        assert!(m.contains("… (3,999,942 more characters)"), "{m}");
        assert!(m.ends_with(" here"), "{m}");
        assert!(m.chars().count() < 300);
        let m = one_line("bone `a\0b\nc\u{1b}`");
        assert_eq!(m, "bone `a\\u{0}b\\nc\\u{1b}`");
        let many = "word ".repeat(1000);
        let m = one_line(&many);
        assert!(m.chars().count() < 320, "{}", m.chars().count());
        assert!(m.ends_with("more characters)"), "{m}");
    }
}
