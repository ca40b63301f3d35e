//! The machinery behind the controller list in `controller/mod.rs`: the
//! [`controllers!`](crate::controllers) macro that turns the list into the module
//! declarations, the `[controller]` config table, its validation and
//! [`REGISTRY`](super::REGISTRY), and the lookups every front end uses.
//!
//! A controller module provides `NAME`, `SUMMARY`, `SOURCE`, a `Gains` type (its
//! `param_table!`) and `build`. Everything else (the config field and its
//! default, validation, the CLI listing, the FMU's `controller` enumeration and
//! gain variables, the bridge's `RC_*` parameters, the gain tables of
//! `docs/results.md`) is derived from the entry.

use super::{Controller, ControllerConfig, ControllerContext, REGISTRY};
use crate::params::{ParamError, ParamTable, VarSpec};

/// One registry entry.
pub struct ControllerEntry {
    pub name: &'static str,
    pub summary: &'static str,
    pub source: &'static str,
    pub build: fn(&ControllerConfig, &ControllerContext) -> Box<dyn Controller>,
    /// The gain table (the variables of `[controller.<name>]`).
    pub gain_vars: &'static [VarSpec],
    /// Default value of gain `i`.
    pub default_gain: fn(usize) -> Option<f64>,
    /// Gains that bound an interval, lower first ([`ParamTable::ORDERED`]).
    pub ordered: &'static [(&'static str, &'static str)],
}

impl ControllerEntry {
    /// The default gains, in table order: (variable, value).
    pub fn default_gains(&self) -> impl Iterator<Item = (&'static VarSpec, f64)> + '_ {
        self.gain_vars
            .iter()
            .enumerate()
            .filter_map(|(i, v)| (self.default_gain)(i).map(|g| (v, g)))
    }

    /// The [`ordered`](Self::ordered) pairs of the gains `value(i)` (table
    /// order), for a front end that sets the gains one by one: the first pair
    /// whose lower bound is above its upper one, as (lower, upper) names.
    pub fn misordered(&self, value: impl Fn(usize) -> f64) -> Option<(&'static str, &'static str)> {
        let at = |name: &str| {
            self.gain_vars
                .iter()
                .position(|v| v.name == name)
                .map(&value)
        };
        self.ordered
            .iter()
            .copied()
            .find(|&(lo, hi)| match (at(lo), at(hi)) {
                (Some(l), Some(h)) => l > h,
                _ => false,
            })
    }

    /// [`misordered`](Self::misordered) as an error naming both values.
    pub fn check_ordered(&self, value: impl Fn(usize) -> f64) -> Result<(), String> {
        let Some((lo, hi)) = self.misordered(&value) else {
            return Ok(());
        };
        let at = |name: &str| {
            let i = self.gain_vars.iter().position(|v| v.name == name);
            crate::params::Num(i.map_or(f64::NAN, &value))
        };
        Err(format!(
            "{lo} = {} is above {hi} = {}: [{lo}, {hi}] is an interval",
            at(lo),
            at(hi)
        ))
    }
}

/// `ControllerEntry::default_gain` of a gains type.
pub fn default_gain_of<G: ParamTable + Default>(index: usize) -> Option<f64> {
    G::default().get(index)
}

/// `str` equality in a const context (the macro checks each entry's key
/// against the module's `NAME` at compile time).
pub const fn same_name(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() != b.len() {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if a[i] != b[i] {
            return false;
        }
        i += 1;
    }
    true
}

pub fn lookup(name: &str) -> Option<&'static ControllerEntry> {
    REGISTRY.iter().find(|e| e.name == name)
}

pub fn index_of(name: &str) -> Option<usize> {
    REGISTRY.iter().position(|e| e.name == name)
}

pub fn names() -> impl Iterator<Item = &'static str> {
    REGISTRY.iter().map(|e| e.name)
}

/// Build the controller `cfg.name` (validated first).
pub fn build(
    cfg: &ControllerConfig,
    ctx: &ControllerContext,
) -> Result<Box<dyn Controller>, ParamError> {
    cfg.validate()?;
    let entry = lookup(&cfg.name).expect("validated above");
    Ok((entry.build)(cfg, ctx))
}

/// The error for a name that is not in the registry.
pub(super) fn unknown_name(name: &str) -> ParamError {
    ParamError {
        field: "controller.name".into(),
        message: crate::params::unknown_name_message("controller", name, names()),
    }
}

/// Declares the controllers: `module: "registry-name"` per line, in registry
/// order. The index of an entry is public (the FMU's `controller` parameter),
/// so the list is append-only.
#[macro_export]
macro_rules! controllers {
    ($( $(#[$attr:meta])* $module:ident : $key:literal ),+ $(,)?) => {
        $( $(#[$attr])* pub mod $module; )+

        $( $(#[$attr])*
        const _: () = assert!(
            $crate::controller::registry::same_name($module::NAME, $key),
            "the registry key must equal the module's NAME"
        ); )+

        /// The `[controller]` table of a scenario: which controller, the settings
        /// every cascaded controller shares, and every controller's gains (only
        /// the selected one is used).
        #[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
        #[serde(deny_unknown_fields, default)]
        pub struct ControllerConfig {
            /// Registry name, e.g. `dual-nn-smc`.
            pub name: String,
            /// Tilt limit on the roll/pitch references [rad] (docs/model.md#virtual-control).
            pub tilt_max: f64,
            /// Natural frequency of the attitude-reference command filter [rad/s] (docs/model.md#command-filter).
            pub attitude_filter_omega: f64,
            $( $(#[$attr])* #[serde(rename = $key)] pub $module: $module::Gains, )+
        }

        impl Default for ControllerConfig {
            fn default() -> Self {
                let common = CommonSettings::default();
                ControllerConfig {
                    name: DEFAULT_CONTROLLER.into(),
                    tilt_max: common.tilt_max,
                    attitude_filter_omega: common.attitude_filter_omega,
                    $( $(#[$attr])* $module: Default::default(), )+
                }
            }
        }

        impl ControllerConfig {
            /// Validate the selected name and every gain table; errors name the field.
            pub fn validate(&self) -> Result<(), $crate::params::ParamError> {
                if registry::lookup(&self.name).is_none() {
                    return Err(registry::unknown_name(&self.name));
                }
                self.common().validate()?;
                $( $(#[$attr])* self.$module.validate(concat!("controller.", $key))?; )+
                Ok(())
            }

            /// Set gain `index` of the selected controller's table, unchecked
            /// (`ParamTable::set`); false when there is no such gain.
            pub fn set_selected_gain(&mut self, index: usize, value: f64) -> bool {
                $( $(#[$attr])* if self.name == $key {
                    return $crate::params::ParamTable::set(&mut self.$module, index, value);
                } )+
                false
            }
        }

        /// The registry. Order is stable: the index is the FMU's `controller` parameter.
        pub const REGISTRY: &[ControllerEntry] = &[
            $( $(#[$attr])* ControllerEntry {
                name: $module::NAME,
                summary: $module::SUMMARY,
                source: $module::SOURCE,
                build: $module::build,
                gain_vars: <$module::Gains as $crate::params::ParamTable>::VARS,
                default_gain: registry::default_gain_of::<$module::Gains>,
                ordered: <$module::Gains as $crate::params::ParamTable>::ORDERED,
            }, )+
        ];
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The index of a controller is public (the FMU's `controller` parameter,
    /// saved in users' co-simulation set-ups): entries are only ever appended.
    /// Extend this list when you append one; never reorder it.
    #[test]
    fn registry_is_append_only() {
        const PUBLISHED: &[&str] = &[
            "dual-nn-smc",
            "pd",
            "elm-smc",
            "smc",
            "bp-nn-smc",
            "fuzzy-dsc",
            "lqr",
            "backstepping-smc",
            "px4-cascade",
            "se3-geometric",
            "seed001-pd",
        ];
        let now: Vec<&str> = names().collect();
        assert!(now.len() >= PUBLISHED.len());
        assert_eq!(&now[..PUBLISHED.len()], PUBLISHED);
        for (i, n) in PUBLISHED.iter().enumerate() {
            assert_eq!(index_of(n), Some(i));
        }
    }

    #[test]
    fn default_gains_come_from_each_table() {
        for e in REGISTRY {
            let n = e.default_gains().count();
            assert_eq!(n, e.gain_vars.len(), "{}", e.name);
            for (v, g) in e.default_gains() {
                assert_eq!(g, v.start, "{}.{}", e.name, v.name);
            }
        }
    }
}
