//! The shorthands that `PARAMS` (`param_list.rs`) declares its parameters with: a number,
//! a count or a named choice, each with its key, section, label, bounds and help.

macro_rules! float {
    ($key:literal, $section:ident, $label:literal, $unit:literal, $min:expr, $max:expr, $help:literal, |$d:ident| $place:expr) => {
        Param {
            key: $key,
            section: Section::$section,
            label: $label,
            help: $help,
            kind: Kind::Float {
                min: $min,
                max: $max,
                unit: $unit,
                field: |$d| &mut $place,
            },
        }
    };
}

macro_rules! count {
    ($key:literal, $section:ident, $label:literal, $min:expr, $max:expr, $help:literal, |$d:ident| $place:expr) => {
        Param {
            key: $key,
            section: Section::$section,
            label: $label,
            help: $help,
            kind: Kind::Count {
                min: $min,
                max: $max,
                field: |$d| CountField::U32(&mut $place),
            },
        }
    };
}

macro_rules! choice {
    ($key:literal, $section:ident, $label:literal, $ty:ty, $help:literal, |$d:ident| $place:expr) => {
        Param {
            key: $key,
            section: Section::$section,
            label: $label,
            help: $help,
            kind: Kind::Text {
                names: || <$ty as Choice>::ALL.iter().map(|c| c.name()).collect(),
                get: |$d| $place.name().to_owned(),
                set: |$d, s| {
                    $place = <$ty as Choice>::parse_name(s)?;
                    Ok(())
                },
            },
        }
    };
}
