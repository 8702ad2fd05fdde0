//! The one mutator set of the fuzz campaigns (`fuzz_inputs`, `bag_fuzz`, `msgs_cdr`): edits of
//! byte strings (flip, truncate, insert, delete, duplicate, and aligned words or quads replaced by
//! interesting lengths and floats) and line-aware edits of text files (numbers replaced by every
//! special spelling the file formats know, lines deleted, duplicated or swapped, snippets
//! inserted).

use proptest::prelude::*;

/// One edit of a byte string.
#[derive(Debug, Clone)]
pub enum ByteEdit {
    Flip(prop::sample::Index, u8),
    Truncate(prop::sample::Index),
    Insert(prop::sample::Index, Vec<u8>),
    Delete(prop::sample::Index, u16),
    Duplicate(prop::sample::Index, u16),
    /// Overwrite an aligned 32-bit word (a CDR length or count, an MCAP length) with an
    /// interesting value.
    Word(prop::sample::Index, u32),
    /// Overwrite 8 bytes with an interesting float64 or length.
    Quad(prop::sample::Index, u64),
}

pub fn interesting_u32() -> impl Strategy<Value = u32> {
    prop_oneof![
        Just(0u32),
        Just(1),
        Just(2),
        Just(3),
        Just(0x7fff_ffff),
        Just(0x8000_0000),
        Just(u32::MAX),
        Just(u32::MAX - 1),
        0u32..4096,
        any::<u32>(),
    ]
}

pub fn interesting_u64() -> impl Strategy<Value = u64> {
    prop_oneof![
        Just(f64::NAN.to_bits()),
        Just(f64::INFINITY.to_bits()),
        Just(f64::NEG_INFINITY.to_bits()),
        Just(f64::MAX.to_bits()),
        Just((-1e300f64).to_bits()),
        Just(0u64),
        Just(u64::MAX),
        Just(i64::MAX as u64),
        0u64..100_000,
        any::<u64>(),
    ]
}

pub fn byte_edit() -> impl Strategy<Value = ByteEdit> {
    prop_oneof![
        3 => (any::<prop::sample::Index>(), any::<u8>()).prop_map(|(i, b)| ByteEdit::Flip(i, b)),
        1 => any::<prop::sample::Index>().prop_map(ByteEdit::Truncate),
        1 => (any::<prop::sample::Index>(), prop::collection::vec(any::<u8>(), 1..16))
            .prop_map(|(i, b)| ByteEdit::Insert(i, b)),
        1 => (any::<prop::sample::Index>(), 1u16..64).prop_map(|(i, n)| ByteEdit::Delete(i, n)),
        1 => (any::<prop::sample::Index>(), 1u16..64).prop_map(|(i, n)| ByteEdit::Duplicate(i, n)),
        2 => (any::<prop::sample::Index>(), interesting_u32()).prop_map(|(i, v)| ByteEdit::Word(i, v)),
        1 => (any::<prop::sample::Index>(), interesting_u64()).prop_map(|(i, v)| ByteEdit::Quad(i, v)),
    ]
}

pub fn apply_bytes(mut b: Vec<u8>, edits: &[ByteEdit]) -> Vec<u8> {
    for e in edits {
        if b.is_empty() {
            break;
        }
        let n = b.len();
        match e {
            ByteEdit::Flip(i, v) => {
                let i = i.index(n);
                b[i] ^= v | 1;
            }
            ByteEdit::Truncate(i) => b.truncate(i.index(n)),
            ByteEdit::Insert(i, v) => {
                let i = i.index(n + 1);
                b.splice(i..i, v.iter().copied());
            }
            ByteEdit::Delete(i, len) => {
                let i = i.index(n);
                let end = (i + usize::from(*len)).min(n);
                b.drain(i..end);
            }
            ByteEdit::Duplicate(i, len) => {
                let i = i.index(n);
                let end = (i + usize::from(*len)).min(n);
                let copy: Vec<u8> = b[i..end].to_vec();
                b.splice(end..end, copy);
            }
            ByteEdit::Word(i, v) => {
                if n >= 4 {
                    let i = i.index(n - 3) & !3;
                    b[i..i + 4].copy_from_slice(&v.to_le_bytes());
                }
            }
            ByteEdit::Quad(i, v) => {
                if n >= 8 {
                    let i = i.index(n - 7) & !7;
                    b[i..i + 8].copy_from_slice(&v.to_le_bytes());
                }
            }
        }
    }
    b
}

/// Text a number may be replaced by: every spelling of NaN and infinity the file formats know,
/// huge, tiny, zero, negative, and things that are not numbers.
pub const SPECIAL_TOKENS: &[&str] = &[
    "nan",
    "-nan",
    "inf",
    "-inf",
    "+inf",
    ".nan",
    ".inf",
    "-.inf",
    "NaN",
    "Infinity",
    "-Infinity",
    "0",
    "-0",
    "0.0",
    "-0.0",
    "-1",
    "-1.0",
    "1e308",
    "-1e308",
    "1e400",
    "-1e400",
    "1e-320",
    "1.0D+99",
    "1.0E+400",
    "9.9E99",
    "18446744073709551616",
    "9223372036854775807",
    "-9223372036854775808",
    "4294967296",
    "1000000000",
    "\"text\"",
    "[]",
    "{}",
    "[1, 2]",
    "true",
    "~",
    "",
    "'",
    "\"",
    ",",
    ",,",
    "0x10",
    "1_000",
    "1.",
    ".",
];

/// One edit of a text file, line-aware.
#[derive(Debug, Clone)]
pub enum TextEdit {
    /// Replace the n-th number-like token by a special token.
    Number(prop::sample::Index, prop::sample::Index),
    DeleteLine(prop::sample::Index),
    DuplicateLine(prop::sample::Index),
    SwapLines(prop::sample::Index, prop::sample::Index),
    /// Insert text at a character position.
    Insert(prop::sample::Index, String),
    Truncate(prop::sample::Index),
    /// Replace one character.
    Char(prop::sample::Index, char),
}

pub fn text_edit() -> impl Strategy<Value = TextEdit> {
    let snippet = prop_oneof![
        prop::sample::select(SPECIAL_TOKENS).prop_map(str::to_string),
        prop::sample::select(
            &[
                "\n",
                " ",
                "\t",
                "#",
                ":",
                "=",
                "[",
                "]",
                "{",
                "}",
                "-",
                "/**:",
                "ros__parameters:",
                "\n  ros__parameters:\n    x: 1\n",
                "[run]\n",
                "[[a]]\n",
                "a = 1\n",
                "\u{feff}",
                "\u{0}",
                "é",
                "\r\n",
                "*",
                "&a",
                "*a",
                "!!str",
                "---\n",
                "...\n",
                "? ",
                "|\n",
            ][..]
        )
        .prop_map(str::to_string),
        "\\PC{0,12}",
    ];
    prop_oneof![
        4 => (any::<prop::sample::Index>(), any::<prop::sample::Index>())
            .prop_map(|(a, b)| TextEdit::Number(a, b)),
        1 => any::<prop::sample::Index>().prop_map(TextEdit::DeleteLine),
        1 => any::<prop::sample::Index>().prop_map(TextEdit::DuplicateLine),
        1 => (any::<prop::sample::Index>(), any::<prop::sample::Index>())
            .prop_map(|(a, b)| TextEdit::SwapLines(a, b)),
        2 => (any::<prop::sample::Index>(), snippet).prop_map(|(i, s)| TextEdit::Insert(i, s)),
        1 => any::<prop::sample::Index>().prop_map(TextEdit::Truncate),
        1 => (any::<prop::sample::Index>(), any::<char>()).prop_map(|(i, c)| TextEdit::Char(i, c)),
    ]
}

/// Byte ranges of number-like tokens (`-1.5e3`, `.002378`, `76.`).
pub fn number_spans(t: &str) -> Vec<(usize, usize)> {
    let b = t.as_bytes();
    let mut spans = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts =
            b[i].is_ascii_digit() || (b[i] == b'.' && b.get(i + 1).is_some_and(u8::is_ascii_digit));
        let prev_ok = i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_');
        if starts && prev_ok {
            let mut s = i;
            if s > 0 && (b[s - 1] == b'-' || b[s - 1] == b'+') {
                s -= 1;
            }
            let mut j = i;
            while j < b.len()
                && (b[j].is_ascii_digit()
                    || b[j] == b'.'
                    || ((b[j] == b'e' || b[j] == b'E' || b[j] == b'D')
                        && j + 1 < b.len()
                        && (b[j + 1].is_ascii_digit() || b[j + 1] == b'-' || b[j + 1] == b'+'))
                    || ((b[j] == b'-' || b[j] == b'+')
                        && j > 0
                        && matches!(b[j - 1], b'e' | b'E' | b'D')))
            {
                j += 1;
            }
            spans.push((s, j));
            i = j;
        } else {
            i += 1;
        }
    }
    spans
}

pub fn char_boundary(t: &str, i: usize) -> usize {
    let mut i = i.min(t.len());
    while !t.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// Run `check` on `mutated`; on a panic, panic again with the lines that differ from `seed`.
pub fn with_diff(seed: &str, mutated: &str, check: impl FnOnce(&str)) {
    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| check(mutated)));
    if let Err(p) = r {
        let msg = p
            .downcast_ref::<String>()
            .cloned()
            .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_default();
        let a: Vec<&str> = seed.lines().collect();
        let b: Vec<&str> = mutated.lines().collect();
        let changed: Vec<String> = (0..a.len().max(b.len()))
            .filter(|&i| a.get(i) != b.get(i))
            .take(6)
            .map(|i| format!("line {}: {:?} -> {:?}", i + 1, a.get(i), b.get(i)))
            .collect();
        panic!(
            "{msg}\nmutated input, changed lines:\n{}",
            changed.join("\n")
        );
    }
}

pub fn apply_text(mut t: String, edits: &[TextEdit]) -> String {
    for e in edits {
        match e {
            TextEdit::Number(which, token) => {
                let spans = number_spans(&t);
                if spans.is_empty() {
                    continue;
                }
                let (s, end) = spans[which.index(spans.len())];
                let tok = SPECIAL_TOKENS[token.index(SPECIAL_TOKENS.len())];
                t.replace_range(s..end, tok);
            }
            TextEdit::DeleteLine(i) | TextEdit::DuplicateLine(i) => {
                let mut lines: Vec<&str> = t.split_inclusive('\n').collect();
                if lines.is_empty() {
                    continue;
                }
                let k = i.index(lines.len());
                if matches!(e, TextEdit::DeleteLine(_)) {
                    lines.remove(k);
                } else {
                    lines.insert(k, lines[k]);
                }
                t = lines.concat();
            }
            TextEdit::SwapLines(a, b) => {
                let mut lines: Vec<&str> = t.split_inclusive('\n').collect();
                if lines.is_empty() {
                    continue;
                }
                let (a, b) = (a.index(lines.len()), b.index(lines.len()));
                lines.swap(a, b);
                t = lines.concat();
            }
            TextEdit::Insert(i, s) => {
                let i = char_boundary(&t, i.index(t.len() + 1));
                t.insert_str(i, s);
            }
            TextEdit::Truncate(i) => {
                let i = char_boundary(&t, i.index(t.len() + 1));
                t.truncate(i);
            }
            TextEdit::Char(i, c) => {
                if t.is_empty() {
                    continue;
                }
                let s = char_boundary(&t, i.index(t.len()));
                let end = s + t[s..].chars().next().map_or(0, char::len_utf8);
                t.replace_range(s..end, &c.to_string());
            }
        }
    }
    t
}
