//! Levels handed to a running curriculum from outside it (the app's level workshop), and
//! what became of them.
//!
//! A method that keeps levels (PLR⊥, ACCEL, SFL) queues a submitted level, scores it with
//! the protagonist at its next iteration (a scoring step without learning, as its fresh
//! levels are) and offers it to its buffer under its own rules: the buffer may turn it down,
//! and may later evict it, like any other. The queue and the verdicts are part of the
//! generator's saved state, so a checkpoint keeps them.

use serde::{Deserialize, Serialize};

use super::{LevelScore, Method};
use quadseek_sim::Level;

/// A level and the name it was sent under.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Submission {
    pub name: String,
    pub level: Level,
}

/// What became of a submitted level once it was scored.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Verdict {
    pub name: String,
    pub level: Level,
    /// The protagonist's success rate on it, over the episodes that finished.
    pub success_rate: Option<f32>,
    /// Its score in the buffer's terms; `None` where no episode finished.
    pub score: Option<f32>,
    /// Whether the buffer took it in.
    pub admitted: bool,
}

/// The queue of levels waiting to be scored and the verdicts on those that were.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Submissions {
    queued: Vec<Submission>,
    /// The names of the queued levels taken into the step being flown.
    #[serde(default)]
    in_flight: Vec<String>,
    verdicts: Vec<Verdict>,
}

impl Submissions {
    /// Whether nothing was ever submitted (what the state files leave out).
    pub fn is_empty(&self) -> bool {
        self.queued.is_empty() && self.in_flight.is_empty() && self.verdicts.is_empty()
    }

    pub fn push(&mut self, submission: Submission) {
        self.queued.push(submission);
    }

    /// The queued levels for a scoring step (their names wait for [`Submissions::judge`]);
    /// `None` while nothing is queued.
    pub fn take(&mut self) -> Option<Vec<Level>> {
        if self.queued.is_empty() {
            return None;
        }
        let (names, levels) = std::mem::take(&mut self.queued)
            .into_iter()
            .map(|s| (s.name, s.level))
            .unzip();
        self.in_flight = names;
        Some(levels)
    }

    /// Whether the step being flown scores submitted levels.
    pub fn scoring(&self) -> bool {
        !self.in_flight.is_empty()
    }

    /// Books the verdicts on the levels [`Submissions::take`] gave out: `offer` puts a
    /// level and its flight's score to the buffer and answers its score and whether it was
    /// admitted.
    pub fn judge(
        &mut self,
        levels: &[Level],
        scores: &[LevelScore],
        mut offer: impl FnMut(&str, &Level, &LevelScore) -> (Option<f32>, bool),
    ) {
        let names = std::mem::take(&mut self.in_flight);
        for ((name, level), flight) in names.into_iter().zip(levels).zip(scores) {
            let (score, admitted) = offer(&name, level, flight);
            self.verdicts.push(Verdict {
                name,
                level: level.clone(),
                success_rate: flight.success_factor(),
                score,
                admitted,
            });
        }
    }

    /// The names still waiting to be scored.
    pub fn queued_names(&self) -> Vec<String> {
        self.queued
            .iter()
            .map(|s| s.name.clone())
            .chain(self.in_flight.iter().cloned())
            .collect()
    }

    pub fn verdicts(&self) -> &[Verdict] {
        &self.verdicts
    }
}

/// A buffered level as the curriculum view lists it.
#[derive(Clone, Debug, PartialEq)]
pub struct BufferedLevel {
    pub level: Level,
    pub score: Option<f32>,
    /// The name it was submitted under, for a level sent in from outside.
    pub submitted_as: Option<String>,
}

/// A method's buffer for the app's curriculum view.
#[derive(Clone, Debug, PartialEq)]
pub struct BufferView {
    pub method: Method,
    pub size: usize,
    pub capacity: usize,
    pub mean_score: f32,
    /// What the buffer scores: `learnability`, `MaxMC`, ...
    pub score_name: &'static str,
    /// The best-scored levels, best first.
    pub top: Vec<BufferedLevel>,
    pub queued: Vec<String>,
    /// Each submitted level's verdict and whether the buffer holds it now.
    pub verdicts: Vec<(Verdict, bool)>,
}

impl Method {
    /// Whether the method keeps a buffer of levels that a level can be sent to.
    pub fn keeps_levels(self) -> bool {
        matches!(self, Method::Plr | Method::Accel | Method::Sfl)
    }

    /// Why a level cannot be sent to this method's curriculum (`None` where it can).
    pub fn no_buffer_reason(self) -> Option<&'static str> {
        match self {
            Method::Dr => Some(
                "domain randomisation has no level buffer: it draws every level afresh. Send levels to a PLR, ACCEL or SFL run",
            ),
            Method::Thesis => Some(
                "the thesis method has no level buffer: its difficulty schedule draws every level. Send levels to a PLR, ACCEL or SFL run",
            ),
            Method::Paired => Some(
                "PAIRED has no level buffer: its adversary writes every level. Send levels to a PLR, ACCEL or SFL run",
            ),
            Method::Plr | Method::Accel | Method::Sfl => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ued::score::outcomes;
    use quadseek_sim::level::open_test_level;

    #[test]
    fn a_queued_level_is_flown_once_and_judged_under_its_name() {
        let mut s = Submissions::default();
        assert!(s.is_empty() && s.take().is_none());
        let level = open_test_level();
        s.push(Submission {
            name: "dead end".into(),
            level: level.clone(),
        });
        assert_eq!(s.queued_names(), ["dead end"]);
        let levels = s.take().unwrap();
        assert!(s.scoring());
        assert!(s.take().is_none(), "taken once");
        assert_eq!(
            s.queued_names(),
            ["dead end"],
            "still waiting for its score"
        );
        s.judge(&levels, &[outcomes(1, 3)], |name, l, _| {
            assert_eq!((name, l), ("dead end", &level));
            (Some(0.1875), true)
        });
        assert!(!s.scoring() && s.queued_names().is_empty());
        let v = &s.verdicts()[0];
        assert_eq!(
            (v.success_rate, v.score, v.admitted),
            (Some(0.25), Some(0.1875), true)
        );
    }

    #[test]
    fn only_buffer_methods_take_levels_and_the_others_say_why() {
        for method in Method::ALL {
            assert_eq!(method.keeps_levels(), method.no_buffer_reason().is_none());
        }
        assert!(
            Method::Dr
                .no_buffer_reason()
                .unwrap()
                .contains("no level buffer")
        );
    }
}
