//! Mutations of seed inputs: text (layouts, survey files, JSON) by tokens and lines, bytes
//! (WAV files) by header fields and flips. Every draw comes from the caller's seeded
//! generator, so a run is the same sequence of inputs whatever the machine.

use rand::{Rng, RngExt};

/// Values that break assumptions: zero, signs, the ends of the float and integer ranges,
/// values just beyond the limits, and non-numbers.
pub const EXTREMES: [&str; 22] = [
    "0",
    "-0.0",
    "-1",
    "1",
    "0.5",
    "1e-300",
    "1e300",
    "-1e308",
    "1e20",
    "1e6",
    "1e7",
    "0.001",
    "0.00005",
    "4000000000",
    "18446744073709551615",
    "-9223372036854775808",
    "nan",
    "inf",
    "-inf",
    "2.2",
    "3.6",
    "50",
];

/// Random byte strings that a reader may meet in a damaged file.
const JUNK: [&str; 9] = ["", "\"", "[", "]]", "{", "=", "\n[[pipes]]\n", "\u{0}", "\u{feff}"];

/// Positions of the number literals of `text` (start, end).
fn numbers(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts = b[i].is_ascii_digit() || (b[i] == b'-' && b.get(i + 1).is_some_and(u8::is_ascii_digit));
        let inside_word = i > 0 && (b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_' || b[i - 1] == b'.');
        if starts && !inside_word {
            let s = i;
            i += 1;
            while i < b.len() && (b[i].is_ascii_digit() || matches!(b[i], b'.' | b'e' | b'E' | b'-' | b'+' | b'_')) {
                i += 1;
            }
            out.push((s, i));
        } else {
            i += 1;
        }
    }
    out
}

/// Positions of the double-quoted strings of `text`, quotes excluded.
fn strings(text: &str) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut start = None;
    for (i, c) in text.char_indices() {
        if c == '"' {
            match start.take() {
                None => start = Some(i + 1),
                Some(s) => out.push((s, i)),
            }
        }
    }
    out
}

fn pick<'a, T>(rng: &mut impl Rng, v: &'a [T]) -> Option<&'a T> {
    (!v.is_empty()).then(|| &v[rng.random_range(0..v.len())])
}

/// One to four mutations of `text`: a number replaced by an extreme or a scaled value, a
/// string replaced by another of the text's strings, a line deleted, duplicated or moved,
/// junk inserted, or the text cut short.
pub fn text(rng: &mut impl Rng, seed: &str) -> String {
    let mut t = seed.to_string();
    // Half the inputs carry one mutation, to reach past the parser more often.
    let n = if rng.random_bool(0.5) { 1 } else { rng.random_range(2..=4) };
    for _ in 0..n {
        match rng.random_range(0..10) {
            0..=3 => {
                if let Some(&(s, e)) = pick(rng, &numbers(&t)) {
                    let v = if rng.random_bool(0.7) {
                        EXTREMES[rng.random_range(0..EXTREMES.len())].to_string()
                    } else {
                        let x: f64 = t[s..e].replace('_', "").parse().unwrap_or(1.0);
                        format!("{}", x * [0.0, -1.0, 0.5, 2.0, 10.0, 1000.0][rng.random_range(0..6)])
                    };
                    t.replace_range(s..e, &v);
                }
            }
            4 => {
                let s = strings(&t);
                if let (Some(&(a0, a1)), Some(&(b0, b1))) = (pick(rng, &s), pick(rng, &s)) {
                    let replacement = t[b0..b1].to_string();
                    t.replace_range(a0..a1, &replacement);
                }
            }
            5..=7 => {
                let mut lines: Vec<String> = t.lines().map(str::to_string).collect();
                if lines.is_empty() {
                    continue;
                }
                let i = rng.random_range(0..lines.len());
                match rng.random_range(0..3) {
                    0 => {
                        lines.remove(i);
                    }
                    1 => {
                        let l = lines[i].clone();
                        lines.insert(rng.random_range(0..=lines.len()), l);
                    }
                    _ => {
                        let j = rng.random_range(0..lines.len());
                        lines.swap(i, j);
                    }
                }
                t = lines.join("\n");
            }
            8 => {
                let mut at = rng.random_range(0..=t.len());
                while !t.is_char_boundary(at) {
                    at -= 1;
                }
                t.insert_str(at, JUNK[rng.random_range(0..JUNK.len())]);
            }
            _ => {
                let mut at = rng.random_range(0..=t.len());
                while !t.is_char_boundary(at) {
                    at -= 1;
                }
                t.truncate(at);
            }
        }
    }
    t
}

/// One to four mutations of a WAV file: a header field (format, channels, rate, bits, block
/// alignment, chunk sizes) set to an odd value, bytes flipped, the file cut short, or samples
/// set to NaN or infinity.
pub fn wav(rng: &mut impl Rng, seed: &[u8]) -> Vec<u8> {
    let mut b = seed.to_vec();
    // Offsets of the canonical 44-byte header's fields (and their sizes).
    const FIELDS: [(usize, usize); 9] = [(4, 4), (16, 4), (20, 2), (22, 2), (24, 4), (28, 4), (32, 2), (34, 2), (40, 4)];
    const ODD: [u32; 9] = [0, 1, 2, 3, 7, 8, 24, 0xFFFF, 0xFFFF_FFFF];
    for _ in 0..rng.random_range(1..=4) {
        match rng.random_range(0..6) {
            0..=1 => {
                let (at, size) = FIELDS[rng.random_range(0..FIELDS.len())];
                let v = ODD[rng.random_range(0..ODD.len())].to_le_bytes();
                if at + size <= b.len() {
                    b[at..at + size].copy_from_slice(&v[..size]);
                }
            }
            2 => {
                for _ in 0..rng.random_range(1..8) {
                    if !b.is_empty() {
                        let i = rng.random_range(0..b.len());
                        b[i] ^= 1 << rng.random_range(0..8);
                    }
                }
            }
            3 => {
                let n = rng.random_range(0..=b.len());
                b.truncate(n);
            }
            4 => {
                if b.len() > 48 {
                    let i = 44 + 4 * rng.random_range(0..(b.len() - 44) / 4);
                    let v = [f32::NAN, f32::INFINITY, f32::MAX, -0.0][rng.random_range(0..4)];
                    b[i..i + 4].copy_from_slice(&v.to_le_bytes());
                }
            }
            _ => {
                let extra: Vec<u8> = (0..rng.random_range(0..64)).map(|_| rng.random()).collect();
                b.extend(extra);
            }
        }
    }
    b
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn numbers_and_strings_are_found() {
        let t = "a = 1.5\nb = \"x\"\nc = [-2e3, 4]\nid_2 = 3";
        let n: Vec<&str> = numbers(t).iter().map(|&(s, e)| &t[s..e]).collect();
        assert_eq!(n, vec!["1.5", "-2e3", "4", "3"]);
        let s: Vec<&str> = strings(t).iter().map(|&(s, e)| &t[s..e]).collect();
        assert_eq!(s, vec!["x"]);
    }

    #[test]
    fn mutations_are_deterministic_and_change_the_input() {
        let seed = "length_m = 21.6\ndiameter_m = 0.15\nid = \"a\"\nto = \"b\"\n";
        let run = |k: u64| -> Vec<String> {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(k);
            (0..50).map(|_| text(&mut rng, seed)).collect()
        };
        assert_eq!(run(1), run(1));
        let changed = run(1).iter().filter(|t| t.as_str() != seed).count();
        assert!(changed >= 45, "{changed} of 50 mutated");
    }
}
