//! What ending a contact test somewhere costs the oracle's pilot: the ranking its plans are
//! chosen by, whether it flies on the level ([`super::oracle_flight`]) or on the map it
//! fused ([`super::sensed_map`]).

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Cost {
    Reaches,
    Flies(f32),
    Collides,
}

impl Cost {
    /// Lower is better; reaching the target a step later ranks below reaching it now.
    pub fn rank(self, later: bool) -> f32 {
        match self {
            Cost::Reaches if later => f32::MIN,
            Cost::Reaches => f32::NEG_INFINITY,
            Cost::Flies(d) => d,
            Cost::Collides => f32::INFINITY,
        }
    }
}
