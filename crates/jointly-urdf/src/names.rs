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
        let contained = lower.chars().count().min(lc.chars().count()) >= 3
            && (lc.contains(&lower) || lower.contains(&lc));
        let d = levenshtein(&target, &lc, &mut row);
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

/// ` (closest: 'a', 'b')`, or nothing when there is no candidate.
pub(crate) fn suffix(closest: &[String]) -> String {
    if closest.is_empty() {
        return String::new();
    }
    let list: Vec<String> = closest.iter().map(|c| format!("'{c}'")).collect();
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
    }
}
