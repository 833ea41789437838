//! Natural ordering of file names.

use std::cmp::Ordering;

/// Compares two names "naturally": runs of ASCII digits compare by numeric
/// value (`model_2` < `model_10`, `a1b2` < `a1b10`), other text compares
/// case-insensitively, a digit run sorts before text. Names that are equal
/// under these rules (`model_02` vs `model_2`, `A` vs `a`) are ordered by
/// plain byte comparison, so the order is total and deterministic: the
/// result is `Equal` only for identical strings.
pub fn natural_cmp(a: &str, b: &str) -> Ordering {
    natural_key_cmp(a.as_bytes(), b.as_bytes()).then_with(|| a.cmp(b))
}

fn natural_key_cmp(a: &[u8], b: &[u8]) -> Ordering {
    let (mut i, mut j) = (0usize, 0usize);
    loop {
        match (a.get(i), b.get(j)) {
            (None, None) => return Ordering::Equal,
            (None, Some(_)) => return Ordering::Less,
            (Some(_), None) => return Ordering::Greater,
            (Some(&x), Some(&y)) => {
                let (dx, dy) = (x.is_ascii_digit(), y.is_ascii_digit());
                if dx && dy {
                    let ei = run_end(a, i);
                    let ej = run_end(b, j);
                    let na = strip_zeros(a.get(i..ei).unwrap_or_default());
                    let nb = strip_zeros(b.get(j..ej).unwrap_or_default());
                    let ord = na.len().cmp(&nb.len()).then_with(|| na.cmp(nb));
                    if ord != Ordering::Equal {
                        return ord;
                    }
                    i = ei;
                    j = ej;
                } else if dx {
                    return Ordering::Less;
                } else if dy {
                    return Ordering::Greater;
                } else {
                    let ord = x.to_ascii_lowercase().cmp(&y.to_ascii_lowercase());
                    if ord != Ordering::Equal {
                        return ord;
                    }
                    i += 1;
                    j += 1;
                }
            }
        }
    }
}

fn run_end(s: &[u8], mut i: usize) -> usize {
    while s.get(i).is_some_and(u8::is_ascii_digit) {
        i += 1;
    }
    i
}

fn strip_zeros(s: &[u8]) -> &[u8] {
    let k = s.iter().position(|&c| c != b'0').unwrap_or(s.len());
    s.get(k..).unwrap_or_default()
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn orders_naturally() {
        assert_eq!(natural_cmp("model_2", "model_10"), Ordering::Less);
        assert_eq!(natural_cmp("model_10", "model_2"), Ordering::Greater);
        assert_eq!(natural_cmp("a1b2", "a1b10"), Ordering::Less);
        assert_eq!(natural_cmp("model_2.obj", "model_2.obj"), Ordering::Equal);
        // equal numbers, different padding: deterministic, antisymmetric
        let ab = natural_cmp("model_02", "model_2");
        assert_ne!(ab, Ordering::Equal);
        assert_eq!(natural_cmp("model_2", "model_02"), ab.reverse());
        assert_eq!(natural_cmp("model_002", "model_3"), Ordering::Less);
        let mut names = vec!["model_10.obj", "model_9.obj", "model_1.obj", "model_0.obj", "model_100.obj", "model_09.obj"];
        names.sort_by(|a, b| natural_cmp(a, b));
        assert_eq!(names, ["model_0.obj", "model_1.obj", "model_09.obj", "model_9.obj", "model_10.obj", "model_100.obj"]);
        // huge numbers do not overflow
        assert_eq!(natural_cmp("x99999999999999999999999", "x100000000000000000000000"), Ordering::Less);
    }
}
