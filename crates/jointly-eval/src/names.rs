//! Enums named by short lower-case words (`frontal`, `circle`,
//! `circle-constant`): one macro writes `ALL`, `as_str`, `Display` and a
//! case-insensitive `FromStr` whose error lists the accepted words.

use thiserror::Error;

/// Error when parsing a named enum ([`crate::trajectory::Plane`],
/// [`crate::trajectory::Shape`], [`crate::trajectory::Speed`],
/// [`crate::experiment::Experiment`]) from a string.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("unknown {kind} `{got}` (expected one of: {expected})")]
pub struct ParseEnumError {
    /// What was being parsed (`plane`, `shape`, `speed`, `experiment`).
    pub kind: &'static str,
    /// The string that was given.
    pub got: String,
    /// Comma-separated list of accepted values.
    pub expected: &'static str,
}

/// Declares a fieldless enum with a word per variant:
/// `named_enum! { /// doc
///     pub enum Plane: "plane" { /// doc
///         Frontal = "frontal", … } }`.
/// Generates `ALL` (every variant in declaration order), `as_str`,
/// `Display` (the word) and `FromStr` (case-insensitive, surrounding
/// whitespace ignored, [`ParseEnumError`] naming the kind and the words).
macro_rules! named_enum {
    (
        $(#[$meta:meta])*
        pub enum $name:ident : $kind:literal {
            $( $(#[$vmeta:meta])* $variant:ident = $word:literal ),+ $(,)?
        }
    ) => {
        $(#[$meta])*
        pub enum $name {
            $( $(#[$vmeta])* $variant ),+
        }

        impl $name {
            /// Every variant, in declaration order.
            pub const ALL: [$name; [$($word),+].len()] = [$($name::$variant),+];

            /// The variant's word.
            pub fn as_str(self) -> &'static str {
                match self {
                    $( $name::$variant => $word ),+
                }
            }
        }

        impl ::std::fmt::Display for $name {
            fn fmt(&self, f: &mut ::std::fmt::Formatter<'_>) -> ::std::fmt::Result {
                f.write_str(self.as_str())
            }
        }

        impl ::std::str::FromStr for $name {
            type Err = $crate::names::ParseEnumError;
            /// Case-insensitive; surrounding whitespace is ignored.
            fn from_str(s: &str) -> ::std::result::Result<Self, Self::Err> {
                let wanted = s.trim();
                Self::ALL
                    .into_iter()
                    .find(|v| v.as_str().eq_ignore_ascii_case(wanted))
                    .ok_or_else(|| $crate::names::ParseEnumError {
                        kind: $kind,
                        got: s.to_string(),
                        expected: concat!($($word, ", "),+).trim_end_matches(", "),
                    })
            }
        }
    };
}

pub(crate) use named_enum;
