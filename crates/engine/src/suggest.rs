//! "Did you mean": the known name closest to a misspelt one.
//!
//! One helper for every loader of the project (scenario sensors and
//! `[vehicle]` sections, vehicle parameter keys, plant signal names), so
//! that a typo gets the same kind of hint everywhere.

/// The name among `candidates` closest to `name` by edit distance (after
/// ignoring case, `_` and `-`), if it is close enough to be a likely typo:
/// at most 2 edits, or a third of the name's length.
///
/// ```
/// use bondsim_engine::suggest::did_you_mean;
/// let keys = ["mass".to_string(), "yaw_inertia".to_string()];
/// assert_eq!(did_you_mean("masss", &keys), Some("mass"));
/// assert_eq!(did_you_mean("YawInertia", &keys), Some("yaw_inertia"));
/// assert_eq!(did_you_mean("wheelbase", &keys), None);
/// ```
pub fn did_you_mean<'a>(name: &str, candidates: &'a [String]) -> Option<&'a str> {
    let norm = |s: &str| -> Vec<char> {
        s.chars()
            .filter(|c| *c != '_' && *c != '-')
            .map(|c| c.to_ascii_lowercase())
            .collect()
    };
    let a = norm(name);
    let limit = 2.max(a.len() / 3);
    candidates
        .iter()
        .map(|c| (edit_distance(&a, &norm(c)), c))
        .filter(|(d, _)| *d <= limit)
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c.as_str())
}

/// Levenshtein distance between two character sequences.
///
/// ```
/// use bondsim_engine::suggest::edit_distance;
/// let c = |s: &str| s.chars().collect::<Vec<_>>();
/// assert_eq!(edit_distance(&c("kitten"), &c("sitting")), 3);
/// ```
pub fn edit_distance(a: &[char], b: &[char]) -> usize {
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    let mut cur = vec![0; b.len() + 1];
    for (i, ca) in a.iter().enumerate() {
        cur[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let sub = prev[j] + usize::from(ca != cb);
            cur[j + 1] = sub.min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        std::mem::swap(&mut prev, &mut cur);
    }
    prev[b.len()]
}
