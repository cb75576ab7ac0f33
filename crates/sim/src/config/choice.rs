//! Options chosen by name: every enum of the config is one, so that the command line, the
//! app's menus, the Python keywords and config files spell them alike.

/// An option of the config, named as config files, flags and keywords spell it.
pub trait Choice: Copy + PartialEq + 'static {
    /// Every option, in the order menus and help list them.
    const ALL: &'static [Self];
    /// What the error of a bad name calls the option (`reward`, `state`, …).
    const WHAT: &'static str;

    fn name(self) -> &'static str;

    /// The option named `s`, or an error listing the names.
    fn parse_name(s: &str) -> Result<Self, String> {
        Self::ALL
            .iter()
            .copied()
            .find(|c| c.name() == s)
            .ok_or_else(|| {
                let names: Vec<&str> = Self::ALL.iter().map(|c| c.name()).collect();
                format!(
                    "{}: expected one of {}, got `{s}`",
                    Self::WHAT,
                    names.join(", ")
                )
            })
    }
}

/// `Display` and `FromStr` of a [`Choice`] by its name.
macro_rules! named_choice {
    ($ty:ty) => {
        impl std::fmt::Display for $ty {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str($crate::config::choice::Choice::name(*self))
            }
        }

        impl std::str::FromStr for $ty {
            type Err = String;
            fn from_str(s: &str) -> Result<Self, Self::Err> {
                <$ty as $crate::config::choice::Choice>::parse_name(s)
            }
        }
    };
}
pub(crate) use named_choice;
