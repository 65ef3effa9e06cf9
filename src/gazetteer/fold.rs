//! Name folding for matching: case, accents (macrons), punctuation and spacing are ignored.

use unicode_normalization::char::is_combining_mark;
use unicode_normalization::UnicodeNormalization;

/// Generic words that say what kind of place a name is, not which: ignored by token and fuzzy
/// scoring (never by exact matching).
const GENERIC_WORDS: &[&str] = &[
    "island", "islands", "isle", "isles", "islet", "islets", "is", "rock", "rocks", "reef", "the",
    "of", "and",
];

/// Folds a name to its matching key: NFD decomposition without combining marks (ā → a), lower
/// case, apostrophes dropped, every other run of non-alphanumeric characters (`/`, `-`, `(`,
/// spaces) one space, trimmed.
///
/// ```
/// use atoll::gazetteer::fold_name;
/// assert_eq!(fold_name("  Mākaro/Ward  Island "), "makaro ward island");
/// assert_eq!(fold_name("Bedloe's Island"), "bedloes island");
/// ```
pub fn fold_name(name: &str) -> String {
    let mut out = String::with_capacity(name.len());
    let mut pending_space = false;
    for c in name.nfd() {
        if is_combining_mark(c) || matches!(c, '\'' | '\u{2019}' | '\u{2018}' | '`') {
            continue;
        }
        if c.is_alphanumeric() {
            if pending_space && !out.is_empty() {
                out.push(' ');
            }
            pending_space = false;
            out.extend(c.to_lowercase());
        } else {
            pending_space = true;
        }
    }
    out
}

/// Whether a folded word is generic ("island", "rocks", …).
pub fn is_generic(word: &str) -> bool {
    GENERIC_WORDS.contains(&word)
}

/// The significant (non-generic) words of a folded name.
pub fn significant_tokens(folded: &str) -> Vec<&str> {
    folded
        .split(' ')
        .filter(|w| !w.is_empty() && !is_generic(w))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn folds_case_accents_punctuation_and_spaces() {
        assert_eq!(fold_name("Matiu / Somes Island"), "matiu somes island");
        assert_eq!(fold_name("matiu/somes island"), "matiu somes island");
        assert_eq!(fold_name("MŌTĪTĪ ISLAND"), "motiti island");
        assert_eq!(fold_name("Ōmāui Island"), "omaui island");
        assert_eq!(fold_name("Sugar-Loaf Rocks"), "sugar loaf rocks");
        assert_eq!(
            fold_name("Pitt Island (Rangiauria)"),
            "pitt island rangiauria"
        );
        assert_eq!(fold_name("Île d’Yeu"), "ile dyeu");
        assert_eq!(fold_name(" ,;/ "), "");
        // Precomposed and decomposed macrons fold alike.
        assert_eq!(fold_name("Ma\u{0304}karo"), fold_name("M\u{0101}karo"));
    }

    #[test]
    fn significant_tokens_drop_generic_words() {
        assert_eq!(significant_tokens("the brothers islands"), vec!["brothers"]);
        assert_eq!(significant_tokens("island"), Vec::<&str>::new());
        assert!(is_generic("rock"));
        assert!(!is_generic("matiu"));
    }
}
