//! What a simulation parameter is. Each is declared once, in `PARAMS` (`param_list.rs`),
//! with its key, its help, its bounds and where it lives in the config, and everything that
//! sets or shows a parameter reads that list: the command line's flags (`--lidar-range`),
//! the Python keywords (`lidar_range=…`), the app's Simulation tab, and the bounds that
//! [`SimConfigDraft::build`] checks. A parameter's default is [`SimConfigDraft::default`]'s
//! value.

use super::SimConfigDraft;
use crate::error::ConfigError;

/// The part of the config a parameter belongs to (and the app's section it is shown in).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Section {
    Generator,
    Sensors,
    Rules,
    Motion,
    /// The quadrotor's airframe and rates (part of the motion config).
    Dynamics,
    Conditions,
    /// The bounds each episode draws its conditions from (domain randomisation).
    Randomised,
}

impl Section {
    pub const ALL: [Section; 7] = [
        Section::Generator,
        Section::Sensors,
        Section::Rules,
        Section::Motion,
        Section::Dynamics,
        Section::Conditions,
        Section::Randomised,
    ];

    pub fn title(self) -> &'static str {
        match self {
            Section::Generator => "World",
            Section::Sensors => "Sensors",
            Section::Rules => "Rules",
            Section::Motion => "Motion",
            Section::Dynamics => "Dynamics",
            Section::Conditions => "Conditions",
            Section::Randomised => "Randomised conditions",
        }
    }
}

/// The least value a number may take.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Lower {
    AtLeast(f32),
    Above(f32),
}

/// A count field of the config.
pub enum CountField<'a> {
    Usize(&'a mut usize),
    U32(&'a mut u32),
}

/// What a parameter holds, with its bounds and its place in the config.
#[derive(Clone, Copy)]
pub enum Kind {
    /// A number from `min` to `max` (inclusive), in `unit`.
    Float {
        min: Lower,
        max: f32,
        unit: &'static str,
        field: fn(&mut SimConfigDraft) -> &mut f32,
    },
    /// A whole number from `min` to `max`.
    Count {
        min: u64,
        max: u64,
        field: fn(&mut SimConfigDraft) -> CountField<'_>,
    },
    /// A whole number from `min` to `max`, or none for the automatic value.
    OptionalCount {
        min: u32,
        max: u32,
        auto: &'static str,
        field: fn(&mut SimConfigDraft) -> &mut Option<u32>,
    },
    /// A switch: giving it (the flag, or the keyword `true`) sets `field` to `given`.
    Switch {
        given: bool,
        field: fn(&mut SimConfigDraft) -> &mut bool,
    },
    /// Text: one of `names` where there are any, else free text parsed by `set`.
    Text {
        names: fn() -> Vec<&'static str>,
        get: fn(&SimConfigDraft) -> String,
        set: fn(&mut SimConfigDraft, &str) -> Result<(), String>,
    },
}

/// One simulation parameter.
#[derive(Clone, Copy)]
pub struct Param {
    /// The config field it sets, the Python keyword, and (dashed) the command-line flag;
    /// errors name it.
    pub key: &'static str,
    pub section: Section,
    /// The app's label.
    pub label: &'static str,
    pub help: &'static str,
    pub kind: Kind,
}

/// A value given for a parameter: typed (Python keywords) or as text (flags).
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    Bool(bool),
    Int(i64),
    Float(f64),
    Text(String),
    /// No value: the automatic one, where the parameter has one.
    None,
}

impl std::fmt::Display for Value {
    /// As a user typed it: `true`, `3`, `0.5`, `"text"`, `none`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Value::Bool(on) => write!(f, "{on}"),
            Value::Int(v) => write!(f, "{v}"),
            Value::Float(v) => write!(f, "{v}"),
            Value::Text(text) => write!(f, "`{text}`"),
            Value::None => f.write_str("none"),
        }
    }
}

impl std::fmt::Debug for Param {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Param({})", self.key)
    }
}

impl PartialEq for Param {
    fn eq(&self, other: &Param) -> bool {
        self.key == other.key
    }
}

impl Param {
    /// The command-line flag, without its dashes: the key, dashed.
    pub fn flag(&self) -> String {
        self.key.replace('_', "-")
    }

    /// The value `draft` holds, as text (a switch's is whether it is given).
    pub fn get(&self, draft: &SimConfigDraft) -> String {
        let mut copy = *draft;
        match self.kind {
            Kind::Float { field, .. } => field(&mut copy).to_string(),
            Kind::Count { field, .. } => match field(&mut copy) {
                CountField::Usize(v) => v.to_string(),
                CountField::U32(v) => v.to_string(),
            },
            Kind::OptionalCount { field, .. } => match field(&mut copy) {
                Some(v) => v.to_string(),
                None => "auto".to_owned(),
            },
            Kind::Switch { given, field } => (*field(&mut copy) == given).to_string(),
            Kind::Text { get, .. } => get(draft),
        }
    }

    /// Sets this parameter in `draft` to `value`; the error names the key.
    pub fn set(&self, draft: &mut SimConfigDraft, value: &Value) -> Result<(), ConfigError> {
        let bad = |expected: &str| {
            ConfigError::new(self.key, format!("expected {expected}, got {value}"))
        };
        match (self.kind, value) {
            (_, Value::Text(text)) => return self.set_text(draft, text),
            (Kind::Float { field, .. }, Value::Float(v)) => *field(draft) = *v as f32,
            (Kind::Float { field, .. }, Value::Int(v)) => *field(draft) = *v as f32,
            (Kind::Float { .. }, _) => return Err(bad("a number")),
            (Kind::Count { field, .. }, Value::Int(v)) => {
                let v = u64::try_from(*v).map_err(|_| bad("a count"))?;
                set_count(field(draft), v, self.key)?;
            }
            (Kind::Count { .. }, _) => return Err(bad("a whole number")),
            (Kind::OptionalCount { field, .. }, Value::Int(v)) => {
                *field(draft) = Some(u32::try_from(*v).map_err(|_| bad("a step count"))?);
            }
            (Kind::OptionalCount { field, .. }, Value::None) => *field(draft) = None,
            (Kind::OptionalCount { .. }, _) => return Err(bad("a whole number or none")),
            (Kind::Switch { given, field }, Value::Bool(on)) => {
                *field(draft) = if *on { given } else { !given };
            }
            (Kind::Switch { .. }, _) => return Err(bad("true or false")),
            (Kind::Text { .. }, _) => return Err(bad("text")),
        }
        Ok(())
    }

    /// Sets this parameter from text, as a flag gives it (a switch's text is `true` or
    /// `false`; numbers parse straight to the field's type).
    pub fn set_text(&self, draft: &mut SimConfigDraft, text: &str) -> Result<(), ConfigError> {
        let bad = |expected: &str| {
            ConfigError::new(self.key, format!("expected {expected}, got `{text}`"))
        };
        match self.kind {
            Kind::Float { field, .. } => {
                *field(draft) = text.trim().parse().map_err(|_| bad("a number"))?;
            }
            Kind::Count { field, .. } => {
                let v = text.trim().parse().map_err(|_| bad("a whole number"))?;
                set_count(field(draft), v, self.key)?;
            }
            Kind::OptionalCount { field, .. } => {
                *field(draft) = match text.trim() {
                    "auto" => None,
                    t => Some(t.parse().map_err(|_| bad("a whole number or `auto`"))?),
                };
            }
            Kind::Switch { given, field } => {
                let on: bool = text.trim().parse().map_err(|_| bad("true or false"))?;
                *field(draft) = if on { given } else { !given };
            }
            Kind::Text { set, .. } => {
                set(draft, text).map_err(|message| ConfigError::new(self.key, message))?;
            }
        }
        Ok(())
    }

    /// Whether `draft`'s value lies within this parameter's bounds; the error names the
    /// key and the bounds.
    pub fn check(&self, draft: &SimConfigDraft) -> Result<(), ConfigError> {
        let mut copy = *draft;
        match self.kind {
            Kind::Float {
                min,
                max,
                unit,
                field,
            } => {
                let v = *field(&mut copy);
                let (low_ok, low) = match min {
                    Lower::AtLeast(m) => (v >= m, format!("at least {m}{unit}")),
                    Lower::Above(m) => (v > m, format!("above {m}{unit}")),
                };
                let problem = if !v.is_finite() {
                    Some("must be a finite number".to_owned())
                } else if !low_ok {
                    Some(format!("must be {low}"))
                } else if v > max {
                    Some(format!("must be at most {max}{unit}"))
                } else {
                    None
                };
                match problem {
                    Some(p) => Err(ConfigError::new(self.key, format!("{p}, got {v}"))),
                    None => Ok(()),
                }
            }
            Kind::Count { min, max, field } => {
                let v = match field(&mut copy) {
                    CountField::Usize(v) => *v as u64,
                    CountField::U32(v) => u64::from(*v),
                };
                count_within(self.key, v, min, max)
            }
            Kind::OptionalCount {
                min, max, field, ..
            } => match *field(&mut copy) {
                Some(v) => count_within(self.key, u64::from(v), u64::from(min), u64::from(max)),
                None => Ok(()),
            },
            Kind::Switch { .. } | Kind::Text { .. } => Ok(()),
        }
    }
}

/// `Ok` for a count in `min..=max`, else the error naming `key` and the bounds.
fn count_within(key: &'static str, v: u64, min: u64, max: u64) -> Result<(), ConfigError> {
    ConfigError::check((min..=max).contains(&v), key, || match min {
        0 => format!("must be at most {max}, got {v}"),
        _ => format!("must be between {min} and {max}, got {v}"),
    })
}

fn set_count(field: CountField<'_>, v: u64, key: &'static str) -> Result<(), ConfigError> {
    let too_big = || ConfigError::new(key, format!("{v} is too large"));
    match field {
        CountField::Usize(f) => *f = usize::try_from(v).map_err(|_| too_big())?,
        CountField::U32(f) => *f = u32::try_from(v).map_err(|_| too_big())?,
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::PARAMS;

    #[test]
    fn every_parameter_reads_back_what_it_was_given_and_its_default_is_in_bounds() {
        let defaults = SimConfigDraft::default();
        for p in PARAMS {
            p.check(&defaults).unwrap();
            let mut draft = defaults;
            let text = p.get(&defaults);
            p.set_text(&mut draft, &text).unwrap();
            assert_eq!(draft, defaults, "{}", p.key);
        }
        let mut keys: Vec<&str> = PARAMS.iter().map(|p| p.key).collect();
        keys.sort_unstable();
        keys.dedup();
        assert_eq!(keys.len(), PARAMS.len(), "keys are unique");
    }
}
