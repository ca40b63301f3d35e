//! The one variable table.
//!
//! Every tunable number in rotorsim (plant parameters, controller gains) is declared
//! once, with its unit, range and description, through [`param_table!`]. The macro
//! yields a plain serde struct (the TOML config), a static [`VarSpec`] table (FMU
//! model descriptions, bridge parameters, CSV headers) and index-based get/set.

use std::fmt;

/// One declared variable: name, unit, range, start value and description.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VarSpec {
    pub name: &'static str,
    /// SI unit in FMI notation (`kg`, `N.s2`, `rad/s`, `1` for dimensionless).
    pub unit: &'static str,
    pub start: f64,
    pub min: f64,
    pub max: f64,
    /// May change while a simulation runs (takes effect at the next control step).
    pub tunable: bool,
    pub description: &'static str,
    /// Set for a controller signal that is an adapted estimate (an adaptive gain, a
    /// weight norm): the run-health checks watch it for drift and for its bound.
    pub adapted: Option<Adapted>,
}

/// An adapted estimate's bound, if the controller enforces one: |value| ≤
/// `factor` × the controller's own gain named `gain` (its projection bound).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Adapted {
    pub bound: Option<(&'static str, f64)>,
}

impl VarSpec {
    /// An output/input/state signal: no range, not tunable.
    pub const fn signal(name: &'static str, unit: &'static str, description: &'static str) -> Self {
        VarSpec {
            name,
            unit,
            start: 0.0,
            min: f64::NEG_INFINITY,
            max: f64::INFINITY,
            tunable: false,
            description,
            adapted: None,
        }
    }

    /// A controller signal that is an adapted estimate, bounded (when `bound` is
    /// given) by `factor` × the gain `gain` of the controller's table.
    pub const fn adapted(
        name: &'static str,
        unit: &'static str,
        description: &'static str,
        bound: Option<(&'static str, f64)>,
    ) -> Self {
        let mut v = Self::signal(name, unit, description);
        v.adapted = Some(Adapted { bound });
        v
    }
}

/// A field failed validation. `field` is the dotted config path (`plant.mass`).
#[derive(Clone, Debug, PartialEq)]
pub struct ParamError {
    pub field: String,
    pub message: String,
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.field.is_empty() {
            write!(f, "{}", self.message)
        } else {
            write!(f, "config field `{}`: {}", self.field, self.message)
        }
    }
}

impl std::error::Error for ParamError {}

/// The candidate closest to a misspelt `word`, if one is close enough to be a
/// likely typo (Jaro–Winkler similarity ≥ 0.8, as clap suggests; a candidate equal
/// up to case wins outright).
pub fn did_you_mean<'a>(
    word: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> Option<&'a str> {
    let mut best: Option<(f64, &'a str)> = None;
    for c in candidates {
        let score = if c.eq_ignore_ascii_case(word) {
            2.0
        } else {
            strsim::jaro_winkler(word, c)
        };
        if score >= 0.8 && best.is_none_or(|(b, _)| score > b) {
            best = Some((score, c));
        }
    }
    best.map(|(_, c)| c)
}

/// "unknown controller `pdd` (did you mean `pd`?); known: a, b, c": the message for
/// a name that is not among `known`.
pub fn unknown_name_message<'a>(
    what: &str,
    name: &str,
    known: impl IntoIterator<Item = &'a str>,
) -> String {
    let list: Vec<&str> = known.into_iter().collect();
    let hint = did_you_mean(name, list.iter().copied())
        .map(|s| format!(" (did you mean `{s}`?)"))
        .unwrap_or_default();
    format!("unknown {what} `{name}`{hint}; known: {}", list.join(", "))
}

/// A number as a message shows it: the shortest form that reads back to the same
/// value, in exponent form when it is very large or very small (`1e-9`,
/// `1e300`), so that an error never spells out hundreds of digits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Num(pub f64);

impl std::fmt::Display for Num {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let a = self.0.abs();
        if a == 0.0 || !a.is_finite() || (1e-4..1e16).contains(&a) {
            write!(f, "{}", self.0)
        } else {
            write!(f, "{:e}", self.0)
        }
    }
}

/// Check one value against its declaration.
pub fn check(spec: &VarSpec, prefix: &str, v: f64) -> Result<(), ParamError> {
    let field = || {
        if prefix.is_empty() {
            spec.name.to_string()
        } else {
            format!("{prefix}.{}", spec.name)
        }
    };
    if !v.is_finite() {
        return Err(ParamError {
            field: field(),
            message: format!("must be a finite number, got {}", Num(v)),
        });
    }
    match out_of_range(v, (spec.min, spec.max), spec.unit) {
        Some(message) => Err(ParamError {
            field: field(),
            message,
        }),
        None => Ok(()),
    }
}

/// `None` when `lo <= v <= hi`, else the message every range check gives:
/// "`v` is out of range [`lo`, `hi`] `unit`" (a NaN is out of every range); a
/// dimensionless unit ("1" or none) is not written.
pub fn out_of_range(v: f64, (lo, hi): (f64, f64), unit: &str) -> Option<String> {
    (!(lo..=hi).contains(&v)).then(|| {
        let unit = match unit {
            "" | "1" => String::new(),
            u => format!(" {u}"),
        };
        format!(
            "{} is out of range [{}, {}]{unit}",
            Num(v),
            Num(lo),
            Num(hi)
        )
    })
}

/// A struct of f64 parameters declared by [`param_table!`].
pub trait ParamTable {
    const VARS: &'static [VarSpec];
    /// Pairs of variables that bound an interval, lower first: `validate`
    /// refuses a lower bound above its upper one.
    const ORDERED: &'static [(&'static str, &'static str)] = &[];
    /// A relation between several fields that no range can say (the principal
    /// moments of a rigid body): the field it faults and why, checked by
    /// `validate` after the ranges.
    fn relations(&self) -> Result<(), (&'static str, String)> {
        Ok(())
    }
    fn get(&self, index: usize) -> Option<f64>;
    /// Set without validation; use [`ParamTable::set_checked`] for user input.
    fn set(&mut self, index: usize, value: f64) -> bool;

    fn index_of(name: &str) -> Option<usize> {
        Self::VARS.iter().position(|v| v.name == name)
    }

    fn set_checked(&mut self, index: usize, value: f64, prefix: &str) -> Result<(), ParamError> {
        let spec = Self::VARS.get(index).ok_or_else(|| ParamError {
            field: prefix.to_string(),
            message: format!("no parameter with index {index}"),
        })?;
        check(spec, prefix, value)?;
        self.set(index, value);
        Ok(())
    }

    /// Validate every field (finite and in range), every [`ORDERED`](Self::ORDERED)
    /// pair and the [`relations`](Self::relations); the error names the field.
    fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        for (i, spec) in Self::VARS.iter().enumerate() {
            check(spec, prefix, self.get(i).unwrap_or(f64::NAN))?;
        }
        let field = |name: &str| match prefix {
            "" => name.to_string(),
            _ => format!("{prefix}.{name}"),
        };
        let value = |name: &str| Self::index_of(name).and_then(|i| self.get(i));
        for &(lo, hi) in Self::ORDERED {
            if let (Some(l), Some(h)) = (value(lo), value(hi)) {
                if l > h {
                    return Err(ParamError {
                        field: field(lo),
                        message: format!(
                            "{} is above {hi} = {}: [{lo}, {hi}] is an interval",
                            Num(l),
                            Num(h)
                        ),
                    });
                }
            }
        }
        self.relations().map_err(|(name, message)| ParamError {
            field: field(name),
            message,
        })
    }
}

/// Declare a parameter struct and its variable table in one place.
///
/// ```ignore
/// param_table! {
///     /// Doc.
///     pub struct Gains {
///         kp: "1" = 4.0, [0.0, 1e6], tunable, "Proportional gain";
///         // the variable (FMU, bridge) may carry the paper's symbol instead of the field name
///         i1 as "I1": "kg.m2" = 6.8e-2, [1e-6, 1e3], tunable, "Pitch inertia";
///     }
///     // optional: variables that bound an interval, checked by `validate`
///     ordered { kp_min <= kp_max; }
///     // optional: a function `fn(&Gains) -> Result<(), (&'static str, String)>`
///     // for a relation of several fields, checked by `validate` last
///     relations check_gains;
/// }
/// ```
#[macro_export]
macro_rules! param_table {
    (
        $(#[$meta:meta])*
        pub struct $name:ident {
            $( $field:ident $(as $vname:literal)? : $unit:literal = $default:expr, [$min:expr, $max:expr], $tun:ident, $desc:literal; )*
        }
        $( ordered { $( $lo:ident <= $hi:ident; )* } )?
        $( relations $relations:path; )?
    ) => {
        $(#[$meta])*
        #[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
        #[serde(deny_unknown_fields, default)]
        pub struct $name {
            $( #[doc = $desc] pub $field: f64, )*
        }

        impl Default for $name {
            fn default() -> Self {
                Self { $( $field: $default, )* }
            }
        }

        impl $crate::params::ParamTable for $name {
            const VARS: &'static [$crate::params::VarSpec] = &[
                $( $crate::params::VarSpec {
                    name: $crate::param_table!(@name $field $($vname)?),
                    unit: $unit,
                    start: $default,
                    min: $min,
                    max: $max,
                    tunable: $crate::param_table!(@tunable $tun),
                    description: $desc,
                    adapted: None,
                }, )*
            ];
            $( const ORDERED: &'static [(&'static str, &'static str)] =
                &[ $( (stringify!($lo), stringify!($hi)), )* ]; )?
            $( fn relations(&self) -> Result<(), (&'static str, String)> {
                $relations(self)
            } )?
            fn get(&self, index: usize) -> Option<f64> {
                [$( self.$field ),*].get(index).copied()
            }
            fn set(&mut self, index: usize, value: f64) -> bool {
                let fields = [$( &mut self.$field ),*];
                match fields.into_iter().nth(index) {
                    Some(f) => { *f = value; true }
                    None => false,
                }
            }
        }
    };
    (@name $field:ident $vname:literal) => { $vname };
    (@name $field:ident) => { stringify!($field) };
    (@tunable tunable) => { true };
    (@tunable fixed) => { false };
}

/// A table of signals (states, inputs, outputs, controller signals), one line per
/// variable, as [`param_table!`] declares parameters: `name: "unit", "description";`.
/// A signal that is an adapted estimate ends with `, adapted` (no enforced bound)
/// or `, adapted(gain)` (|value| ≤ the controller's gain `gain`, its projection
/// bound; `adapted(gain * factor)` for a multiple of it). The table is an array
/// expression of [`VarSpec`]s, in declaration order.
///
/// ```
/// use rotorsim_model::params::VarSpec;
/// const SIGNALS: &[VarSpec] = &rotorsim_model::signal_table![
///     e: "m", "Tracking error";
///     k_hat: "N", "Adaptive gain", adapted(k_max);
/// ];
/// assert_eq!(SIGNALS[1].adapted.unwrap().bound, Some(("k_max", 1.0)));
/// ```
#[macro_export]
macro_rules! signal_table {
    ($( $name:ident : $unit:literal, $desc:literal $(, adapted $(($($bound:tt)+))?)? ; )*) => {
        [ $( $crate::signal_table!(@spec $name, $unit, $desc $(, adapted $(($($bound)+))?)?), )* ]
    };
    (@spec $name:ident, $unit:literal, $desc:literal) => {
        $crate::params::VarSpec::signal(stringify!($name), $unit, $desc)
    };
    (@spec $name:ident, $unit:literal, $desc:literal, adapted) => {
        $crate::params::VarSpec::adapted(stringify!($name), $unit, $desc, None)
    };
    (@spec $name:ident, $unit:literal, $desc:literal, adapted($gain:ident)) => {
        $crate::params::VarSpec::adapted(stringify!($name), $unit, $desc, Some((stringify!($gain), 1.0)))
    };
    (@spec $name:ident, $unit:literal, $desc:literal, adapted($gain:ident * $factor:expr)) => {
        $crate::params::VarSpec::adapted(stringify!($name), $unit, $desc, Some((stringify!($gain), $factor)))
    };
}
