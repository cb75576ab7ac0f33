//! Configs that have passed their checks. A draft (`TrainConfigDraft`, `UedConfigDraft`,
//! `EvalOptionsDraft`) holds free numbers, as flags, the app's forms, Python keywords or a
//! hand-edited file give them; [`Checked::new`] is the one way to a [`Checked`] config, which can be read but not
//! changed, so a trainer or curriculum is never handed one it cannot run. A change is a new
//! draft, checked again ([`Checked::edited`]). The checked config reads and writes as its
//! draft's JSON, and reading one checks it too.

use serde::{Deserialize, Deserializer, Serialize, Serializer};

use quadseek_sim::ConfigError;

/// A draft's checks; the error names the field as the config file spells it.
pub trait Check {
    fn check(&self) -> Result<(), ConfigError>;
}

/// A draft that passed [`Check::check`]; it dereferences to the draft, read-only.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Checked<D>(pub(crate) D);

impl<D: Check> Checked<D> {
    pub fn new(draft: D) -> Result<Checked<D>, ConfigError> {
        draft.check()?;
        Ok(Checked(draft))
    }
}

impl<D: Check + Clone> Checked<D> {
    /// A copy of the draft, to change and check again.
    pub fn to_draft(&self) -> D {
        self.0.clone()
    }

    /// This config with `edit` applied to its draft, checked again.
    pub fn edited(&self, edit: impl FnOnce(&mut D)) -> Result<Checked<D>, ConfigError> {
        let mut draft = self.to_draft();
        edit(&mut draft);
        Checked::new(draft)
    }
}

impl<D> Checked<D> {
    /// The draft itself, to change and check again.
    pub fn into_draft(self) -> D {
        self.0
    }
}

impl<D> std::ops::Deref for Checked<D> {
    type Target = D;

    fn deref(&self) -> &D {
        &self.0
    }
}

impl<D: Serialize> Serialize for Checked<D> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        self.0.serialize(serializer)
    }
}

impl<'de, D: Deserialize<'de> + Check> Deserialize<'de> for Checked<D> {
    fn deserialize<De: Deserializer<'de>>(deserializer: De) -> Result<Self, De::Error> {
        Checked::new(D::deserialize(deserializer)?).map_err(serde::de::Error::custom)
    }
}
