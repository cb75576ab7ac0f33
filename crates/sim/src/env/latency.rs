//! Delay lines for latency: the command the airframe receives and the observation the
//! policy reads, each a number of control steps late that an episode may change. Room for
//! the longest is made when the env is built (or a level with its own latency installed),
//! so resetting and stepping through them allocate nothing.

use serde::{Deserialize, Serialize};

use crate::config::MAX_LATENCY;

/// Gives back each value pushed `latency` pushes later (at once for no latency).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct Delay<T> {
    slots: Vec<T>,
    next: usize,
}

impl<T: Copy> Delay<T> {
    /// A line `latency` long with room for `room`.
    pub(crate) fn new(latency: usize, room: usize, fill: T) -> Delay<T> {
        let mut slots = Vec::with_capacity(room.max(latency));
        slots.resize(latency, fill);
        Delay { slots, next: 0 }
    }

    /// Makes room for a line `latency` long.
    pub(crate) fn reserve(&mut self, latency: usize) {
        self.slots.reserve(latency.saturating_sub(self.slots.len()));
    }

    /// The line `latency` long, every slot holding `fill`: what comes out before the first
    /// value pushed.
    pub(crate) fn reset(&mut self, latency: usize, fill: T) {
        self.slots.clear();
        self.slots.resize(latency, fill);
        self.next = 0;
    }

    pub(crate) fn push(&mut self, value: T) -> T {
        match self.slots.get_mut(self.next) {
            Some(slot) => {
                let out = std::mem::replace(slot, value);
                self.next = (self.next + 1) % self.slots.len();
                out
            }
            None => value,
        }
    }

    /// Takes `other`'s values into this line's own room (a derived clone would not keep it).
    pub(crate) fn restore_from(&mut self, other: &Delay<T>) {
        self.slots.clone_from(&other.slots);
        self.next = other.next;
    }

    /// Whether `other` is a line this env could hold (a snapshot's).
    pub(crate) fn fits(other: &Delay<T>) -> bool {
        other.slots.len() <= MAX_LATENCY as usize && other.next <= other.slots.len().max(1)
    }

    /// The values queued, oldest first.
    pub(crate) fn queued(&self) -> impl Iterator<Item = &T> {
        let (newer, older) = self.slots.split_at(self.next);
        older.iter().chain(newer)
    }
}

/// A delay line of rows (observations): [`RowDelay::push`] swaps the newest row in and the
/// one `latency` pushes old out, in place.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct RowDelay {
    rows: Vec<f32>,
    width: usize,
    next: usize,
}

impl RowDelay {
    /// A line of `width`-wide rows, `latency` long with room for `room`.
    pub(crate) fn new(latency: usize, room: usize, width: usize) -> RowDelay {
        let mut rows = Vec::with_capacity(room.max(latency) * width);
        rows.resize(latency * width, 0.0);
        RowDelay {
            rows,
            width,
            next: 0,
        }
    }

    /// Makes room for a line `latency` long.
    pub(crate) fn reserve(&mut self, latency: usize) {
        self.rows
            .reserve((latency * self.width).saturating_sub(self.rows.len()));
    }

    /// Makes the line `latency` long; [`RowDelay::fill`] then queues its rows.
    pub(crate) fn set_latency(&mut self, latency: usize) {
        self.rows.resize(latency * self.width, 0.0);
        self.next = 0;
    }

    /// Every queued row becomes `row`.
    pub(crate) fn fill(&mut self, row: &[f32]) {
        for slot in self.rows.chunks_exact_mut(self.width) {
            slot.copy_from_slice(row);
        }
        self.next = 0;
    }

    /// Queues `row` and leaves in it the row pushed `latency` pushes earlier.
    pub(crate) fn push(&mut self, row: &mut [f32]) {
        let latency = self.rows.len() / self.width.max(1);
        if latency == 0 {
            return;
        }
        let at = self.next * self.width;
        row.swap_with_slice(&mut self.rows[at..at + self.width]);
        self.next = (self.next + 1) % latency;
    }

    /// Takes `other`'s rows into this line's own room.
    pub(crate) fn restore_from(&mut self, other: &RowDelay) {
        self.rows.clone_from(&other.rows);
        self.next = other.next;
    }

    /// Whether `other` is a line of this one's rows that this env could hold (a snapshot's).
    pub(crate) fn fits(&self, other: &RowDelay) -> bool {
        let latency = other.rows.len() / other.width.max(1);
        self.width == other.width
            && other.rows.len().is_multiple_of(other.width.max(1))
            && latency <= MAX_LATENCY as usize
            && other.next <= latency.max(1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_delay_line_gives_back_each_value_its_latency_later() {
        let mut line = Delay::new(3, 3, 0);
        let out: Vec<i32> = (1..=6).map(|v| line.push(v)).collect();
        assert_eq!(out, [0, 0, 0, 1, 2, 3]);
        assert_eq!(line.queued().copied().collect::<Vec<_>>(), [4, 5, 6]);
        let mut none = Delay::new(0, 3, 0);
        assert_eq!(none.push(7), 7);
        none.reset(2, 0);
        assert_eq!([none.push(8), none.push(9), none.push(10)], [0, 0, 8]);

        let mut rows = RowDelay::new(2, 2, 2);
        rows.fill(&[0.0, 0.0]);
        let mut seen = Vec::new();
        for v in 1..=4 {
            let mut row = [v as f32, -(v as f32)];
            rows.push(&mut row);
            seen.push(row[0]);
        }
        assert_eq!(seen, [0.0, 0.0, 1.0, 2.0]);
    }
}
