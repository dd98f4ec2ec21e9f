//! "Did you mean": the known names closest to an unknown one.

/// At most this many candidates are listed.
const MAX_CANDIDATES: usize = 3;

/// Up to three names of `candidates` closest to `name` by edit distance
/// (Levenshtein, case-insensitive), closest first. A candidate is listed
/// when its distance is at most a third of the name's length (at least 2),
/// or when one name contains the other (names of 3 characters or more):
/// `hand` finds `right_hand`. Linear in the number of candidates.
pub(crate) fn closest<'a>(
    name: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> Vec<String> {
    let target: Vec<char> = name.to_lowercase().chars().collect();
    let lower = name.to_lowercase();
    let limit = (target.len() / 3).max(2);
    let mut row = Vec::new();
    let mut scored: Vec<(usize, &str)> = Vec::new();
    for c in candidates {
        if c == name {
            continue;
        }
        let lc = c.to_lowercase();
        let n = lc.chars().count();
        let contained = target.len().min(n) >= 3 && (lc.contains(&lower) || lower.contains(&lc));
        // The distance is at least the difference in length: skip the
        // quadratic computation when that alone rules the name out (a
        // 50 000-character name against a robot's links took 0.2 s).
        let d = if contained {
            target.len().abs_diff(n)
        } else if target.len().abs_diff(n) > limit {
            continue;
        } else {
            levenshtein(&target, &lc, &mut row)
        };
        if d <= limit || contained {
            scored.push((d, c));
        }
    }
    scored.sort_unstable();
    scored.dedup_by(|a, b| a.1 == b.1);
    scored
        .into_iter()
        .take(MAX_CANDIDATES)
        .map(|(_, c)| c.to_string())
        .collect()
}

/// A name as quoted in a message: at most 80 characters (then `…`), control
/// characters escaped.
pub(crate) fn shown(name: &str) -> String {
    let mut out: String = name
        .chars()
        .take(80)
        .flat_map(char::escape_default)
        .collect();
    if name.chars().nth(80).is_some() {
        out.push('…');
    }
    out
}

/// ` (closest: 'a', 'b')`, or nothing when there is no candidate.
pub(crate) fn suffix(closest: &[String]) -> String {
    if closest.is_empty() {
        return String::new();
    }
    let list: Vec<String> = closest.iter().map(|c| format!("'{}'", shown(c))).collect();
    format!(" (closest: {})", list.join(", "))
}

/// Edit distance between `a` (chars) and `b`, with one reusable row.
fn levenshtein(a: &[char], b: &str, row: &mut Vec<usize>) -> usize {
    row.clear();
    row.extend(0..=a.len());
    for (j, cb) in b.chars().enumerate() {
        let mut diagonal = row[0];
        row[0] = j + 1;
        for (i, &ca) in a.iter().enumerate() {
            let above = row[i + 1];
            let cost = usize::from(ca != cb);
            row[i + 1] = (diagonal + cost).min(above + 1).min(row[i] + 1);
            diagonal = above;
        }
    }
    row[a.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distance_is_levenshtein() {
        let mut row = Vec::new();
        let d = |a: &str, b: &str, row: &mut Vec<usize>| {
            levenshtein(&a.chars().collect::<Vec<_>>(), b, row)
        };
        assert_eq!(d("kitten", "sitting", &mut row), 3);
        assert_eq!(d("", "abc", &mut row), 3);
        assert_eq!(d("abc", "", &mut row), 3);
        assert_eq!(d("flaw", "lawn", &mut row), 2);
        assert_eq!(d("same", "same", &mut row), 0);
    }

    #[test]
    fn closest_lists_up_to_three_near_names_nearest_first() {
        let links = [
            "base_link",
            "shoulder",
            "elbow",
            "wrist_1",
            "wrist_2",
            "wrist_3",
            "tool0",
            "right_hand",
        ];
        assert_eq!(closest("elbw", links), vec!["elbow"]);
        assert_eq!(
            closest("wrist_4", links),
            vec!["wrist_1", "wrist_2", "wrist_3"]
        );
        assert_eq!(closest("Tool0", links), vec!["tool0"]);
        assert_eq!(closest("hand", links), vec!["right_hand"]);
        assert!(closest("zzzzzzzz", links).is_empty());
        assert_eq!(suffix(&closest("base", links)), " (closest: 'base_link')");
        assert_eq!(suffix(&[]), "");
        // Containment is scored by the difference in length.
        assert_eq!(
            closest("hand", ["right_hand", "hand_link"]),
            vec!["hand_link", "right_hand"]
        );
    }

    #[test]
    fn a_huge_name_is_fast_and_shown_shortened() {
        let huge = "[".repeat(60_000);
        let links: Vec<String> = (0..300).map(|i| format!("link_{i}")).collect();
        let start = std::time::Instant::now();
        assert!(closest(&huge, links.iter().map(String::as_str)).is_empty());
        // (The full distance took ~0.2 s in release; a debug build of the
        // length filter takes a few milliseconds.)
        assert!(start.elapsed().as_secs_f64() < 1.0, "{:?}", start.elapsed());
        let s = shown(&huge);
        assert_eq!(s.chars().count(), 81);
        assert!(s.ends_with('…'));
        assert_eq!(shown("a\nb"), "a\\nb");
    }
}
