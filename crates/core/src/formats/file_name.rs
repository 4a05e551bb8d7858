//! Names from files as file names: the one function, [`file_name`], through which a scenario
//! `name`, a batch `name` and a case's labels become a file or folder name. Names are
//! sanitised, not refused (a label such as `c = 1500 N s/m` is a fine label), by a rule
//! that makes the result always one plain component inside its folder:
//!
//! 1. every character but ASCII letters, digits, `_`, `-` and `.` becomes `_` (so `/`, `\`,
//!    `:`, NUL, control characters and spaces cannot separate, escape or hide anything);
//! 2. leading dots become `_` (no `.`, `..` or hidden file: `..` is `__`, `.hidden` is
//!    `_hidden`), and an empty name is `_`;
//! 3. a name that Windows reserves for devices (`CON`, `NUL`, `COM1`, … with any extension)
//!    gets a `_` after its stem (`COM1_.json`);
//! 4. a name changed by 1–3 (it lost characters: `a b` and `a/b` would both be `a_b`), or
//!    longer than [`MAX_LEN`] bytes (cut: file systems refuse names over 255 bytes), ends in
//!    `~` and 16 hex digits of a 64-bit hash of the whole name, so that two names share a
//!    file name only by a collision of that hash (`Москва` is `______~…`, `Лондон` another
//!    `______~…`).
//!
//! A plain name is its own file name. Names that differ only in case stay apart only on
//! file systems that keep case apart; the callers that name several outputs in one folder (a
//! batch's cases) compare the file names ignoring case and refuse a batch where two cases
//! would share one, naming both.

/// The longest file name [`file_name`] returns [bytes] (below the 255 of common file
/// systems, leaving room for extensions and temporary-file suffixes).
pub const MAX_LEN: usize = 120;

/// The file name for `name` by the rule of this module: one path component that is never
/// empty, `.`, `..`, absolute, or a device name, and never the file name of another name
/// (but for a collision of the 32-bit hash).
pub fn file_name(name: &str) -> String {
    let mut lossy = false;
    let mut out: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.') {
                c
            } else {
                lossy = true;
                '_'
            }
        })
        .collect();
    let dots = out.len() - out.trim_start_matches('.').len();
    if dots > 0 {
        lossy = true;
        out.replace_range(..dots, &"_".repeat(dots));
    }
    if out.is_empty() {
        lossy = true;
        out.push('_');
    }
    // a device name with any extension (`CON`, `com1.json`): `_` after the stem
    let stem_len = out.find('.').unwrap_or(out.len());
    let stem = out[..stem_len].to_ascii_uppercase();
    let reserved = matches!(stem.as_str(), "CON" | "PRN" | "AUX" | "NUL")
        || (stem.len() == 4
            && (stem.starts_with("COM") || stem.starts_with("LPT"))
            && stem.as_bytes()[3].is_ascii_digit());
    if reserved {
        lossy = true;
        out.insert(stem_len, '_');
    }
    // a name that lost characters, or is too long, is told apart by a hash of the whole name
    // (`Москва` and `Лондон` both sanitise to `______`)
    if lossy || out.len() > MAX_LEN {
        // ASCII only by now: any byte index is a char boundary
        out.truncate(MAX_LEN - 17);
        out.push_str(&format!("~{:016x}", fnv1a64(name.as_bytes())));
    }
    out
}

/// Whether `name` is a plain name that may name output files as it is: 1–64 ASCII letters,
/// digits, `_`, `-`, `.`, not starting with `.` (the names of fit data sets, study variables
/// and scenarios; the error says so, rather than [`file_name`] rewriting them).
pub fn is_plain_name(name: &str) -> bool {
    !name.is_empty()
        && name.len() <= 64
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'))
        && !name.starts_with('.')
}

/// The key under which two file names collide: equal ignoring ASCII case (case-insensitive
/// file systems of macOS and Windows).
pub fn collision_key(file_name: &str) -> String {
    file_name.to_ascii_lowercase()
}

/// FNV-1a, 64 bit: a stable hash that tells names apart (32 bits were too few: a search
/// found two names of one sanitised form with one hash; 64 bits leave an accidental
/// collision at about one in 10¹⁹ for a pair).
fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// An error if `text` (a name or label from an input file, printed on the terminal and
/// written into `summary.md` and SVG plots) holds a control character (U+0000–U+001F,
/// U+007F–U+009F: escape sequences, NUL, CR/LF) or a bidirectional override or isolate
/// (U+202A–U+202E, U+2066–U+2069): they would recolour or rewrite the terminal, break the
/// Markdown table and make the SVG ill-formed XML. `field` names it in the error.
pub fn check_printable(field: &str, text: &str) -> crate::Result<()> {
    let bad = text.chars().find(|c| {
        c.is_control()
            || ('\u{202a}'..='\u{202e}').contains(c)
            || ('\u{2066}'..='\u{2069}').contains(c)
    });
    match bad {
        Some(c) => Err(damper::InvalidValue::new(
            field,
            format!("{text:?}"),
            format!(
                "printable text, without control characters or bidirectional overrides (it \
                 holds U+{:04X})",
                u32::from(c)
            ),
        )
        .into()),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_with_control_characters_are_refused() {
        for bad in [
            "a\u{1b}[31mred",
            "x\ny",
            "nul\u{0}x",
            "rtl\u{202e}",
            "c\u{85}",
        ] {
            let e = check_printable("name", bad).unwrap_err().to_string();
            assert!(e.starts_with("`name` = "), "{e}");
            assert!(!e.contains('\u{1b}') && !e.contains('\n'), "escaped: {e}");
        }
        for good in ["hard / iso_c", "Łuczko-ß 2012", "", "../../x"] {
            check_printable("name", good).unwrap();
        }
    }
    use proptest::prelude::*;
    use std::path::{Component, Path};

    #[test]
    fn the_rule_on_the_names_that_used_to_escape() {
        // plain names are their own file names
        for name in ["hard-iso_c_20ms", "1500.0", "a.b-c_d"] {
            assert_eq!(file_name(name), name);
        }
        // the others keep what they can, and a hash of the whole name
        for (name, kept) in [
            ("../../x", "___.._x"),
            ("/etc/passwd", "_etc_passwd"),
            ("..", "__"),
            (".", "_"),
            ("", "_"),
            ("a\\b", "a_b"),
            ("nul\0byte", "nul_byte"),
            ("tab\there", "tab_here"),
            (".hidden", "_hidden"),
            ("C:x", "C_x"),
            ("con", "con_"),
            ("COM1.json", "COM1_.json"),
            ("ärger", "_rger"),
        ] {
            let f = file_name(name);
            assert_eq!(
                f,
                format!("{kept}~{:016x}", fnv1a64(name.as_bytes())),
                "{name:?}"
            );
        }
        // names that sanitise alike stay apart
        assert_ne!(file_name("Москва"), file_name("Лондон"));
        assert_ne!(file_name("日本語"), file_name("ドイツ"));
        assert_ne!(file_name("a b"), file_name("a/b"));
        assert_ne!(file_name("a b"), file_name("a_b"));
        assert_ne!(file_name("con"), file_name("con_"));
        // two names of one sanitised form whose 32-bit hashes collided
        assert_ne!(file_name("m+}^(%!&]^{"), file_name("m{}{,*[ &%+"));
        let long = "x".repeat(300);
        let f = file_name(&long);
        assert_eq!(f.len(), MAX_LEN);
        assert_ne!(f, file_name(&"x".repeat(301)), "long names stay apart");
    }

    proptest! {
        #[test]
        fn any_name_stays_one_component_inside_its_folder(name in any::<String>()) {
            let f = file_name(&name);
            prop_assert!(!f.is_empty() && f.len() <= MAX_LEN + 1);
            let folder = Path::new("out/cases");
            let p = folder.join(&f);
            prop_assert_eq!(p.parent(), Some(folder));
            let last = p.components().next_back();
            prop_assert_eq!(last, Some(Component::Normal(f.as_ref())));
            prop_assert!(!f.starts_with('.'));
            prop_assert!(f.bytes().all(|b| b.is_ascii_alphanumeric() || b"_-.~".contains(&b)));
        }

        #[test]
        fn two_names_never_share_a_file_name(a in any::<String>(), b in any::<String>()) {
            prop_assume!(a != b);
            prop_assert_ne!(file_name(&a), file_name(&b));
        }
    }
}
