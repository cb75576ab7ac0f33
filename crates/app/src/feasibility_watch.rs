//! The A* check of the level being edited, on a thread of its own, so that dragging an
//! obstacle across a 4000×3200 world never waits on a search: each change asks for a new
//! verdict, the thread skips to the latest ask, and the view draws the newest verdict,
//! saying when it is out of date (a search of the fine lattice of a large world takes
//! tens of milliseconds).

use std::sync::mpsc::{Receiver, Sender, channel};
use std::time::Duration;

use quadseek_sim::Level;
use quadseek_sim::level::{Feasibility, Verdict, check};

/// A level to check, numbered in the order asked.
type Ask = (u64, Level, Feasibility);

pub struct FeasibilityWatch {
    asks: Sender<Ask>,
    verdicts: Receiver<(u64, Verdict)>,
    /// The number and the question of the last ask.
    asked: Option<(u64, Level, Feasibility)>,
    latest: Option<(u64, Verdict)>,
}

impl Default for FeasibilityWatch {
    fn default() -> Self {
        let (asks, inbox) = channel::<Ask>();
        let (outbox, verdicts) = channel();
        std::thread::Builder::new()
            .name("quadseek-feasibility".to_owned())
            .spawn(move || {
                // Ends when the watch (the sender of asks) is dropped.
                while let Ok(mut ask) = inbox.recv() {
                    while let Ok(newer) = inbox.try_recv() {
                        ask = newer;
                    }
                    let (revision, level, params) = ask;
                    if outbox.send((revision, check(&level, &params))).is_err() {
                        break;
                    }
                }
            })
            .expect("the OS can start a thread");
        FeasibilityWatch {
            asks,
            verdicts,
            asked: None,
            latest: None,
        }
    }
}

impl FeasibilityWatch {
    /// Asks for the verdict on `level`, unless it was the last level asked about.
    pub fn ask(&mut self, level: &Level, params: Feasibility) {
        if let Some((_, last, last_params)) = &self.asked
            && last == level
            && *last_params == params
        {
            return;
        }
        let number = self.asked.as_ref().map_or(0, |(n, ..)| n + 1);
        self.asked = Some((number, level.clone(), params));
        // The thread only stops with the watch; a send cannot fail before.
        let _ = self.asks.send((number, level.clone(), params));
    }

    /// The newest verdict and whether it is for the level asked about last.
    pub fn verdict(&mut self) -> Option<(&Verdict, bool)> {
        if let Some(newest) = self.verdicts.try_iter().last() {
            self.latest = Some(newest);
        }
        let asked = self.asked.as_ref().map(|(n, ..)| *n);
        self.latest
            .as_ref()
            .map(|(number, verdict)| (verdict, Some(*number) == asked))
    }

    /// Whether the verdict on the level asked about last has not come yet.
    pub fn pending(&mut self) -> bool {
        self.asked.is_some() && !self.verdict().is_some_and(|(_, current)| current)
    }

    /// Waits up to `timeout` for the verdict on the level asked about last (tests, screenshots);
    /// says whether it came.
    pub fn wait(&mut self, timeout: Duration) -> bool {
        let deadline = std::time::Instant::now() + timeout;
        while self.pending() {
            let left = deadline.saturating_duration_since(std::time::Instant::now());
            match self
                .verdicts
                .recv_timeout(left.min(Duration::from_millis(20)))
            {
                Ok(v) => self.latest = Some(v),
                Err(_) if left.is_zero() => return false,
                Err(_) => {}
            }
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use quadseek_sim::level::walled_test_level;

    #[test]
    fn the_newest_ask_gets_its_verdict() {
        let mut watch = FeasibilityWatch::default();
        assert!(watch.verdict().is_none() && !watch.pending());
        let params = Feasibility::for_object_size(32.0);
        watch.ask(&walled_test_level(100.0), params);
        watch.ask(&walled_test_level(0.0), params);
        assert!(watch.wait(Duration::from_secs(30)));
        let (verdict, current) = watch.verdict().unwrap();
        assert!(current);
        assert_eq!(verdict, &Verdict::Infeasible, "the closed wall, asked last");
        watch.ask(&walled_test_level(100.0), params);
        assert!(watch.wait(Duration::from_secs(30)));
        assert!(watch.verdict().unwrap().0.is_feasible());
        // Asking again about the same level asks nothing.
        watch.ask(&walled_test_level(100.0), params);
        assert!(!watch.pending());
    }
}
