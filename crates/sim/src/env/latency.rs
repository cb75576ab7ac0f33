//! Delay lines for latency: the command the airframe receives and the observation the
//! policy reads, each a fixed number of control steps late. Sized when the env is built,
//! so stepping through them allocates nothing.

use serde::{Deserialize, Serialize};

/// Gives back each value pushed `latency` pushes later (at once for no latency).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct Delay<T> {
    slots: Vec<T>,
    next: usize,
}

impl<T: Copy> Delay<T> {
    pub(crate) fn new(latency: usize, fill: T) -> Delay<T> {
        Delay {
            slots: vec![fill; latency],
            next: 0,
        }
    }

    /// Every slot holds `fill`: what comes out before the first value pushed.
    pub(crate) fn reset(&mut self, fill: T) {
        self.slots.fill(fill);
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

    /// Whether `other` has this line's length (a snapshot of the same config).
    pub(crate) fn fits(&self, other: &Delay<T>) -> bool {
        self.slots.len() == other.slots.len() && other.next <= other.slots.len().max(1)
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
    pub(crate) fn new(latency: usize, width: usize) -> RowDelay {
        RowDelay {
            rows: vec![0.0; latency * width],
            width,
            next: 0,
        }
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

    pub(crate) fn fits(&self, other: &RowDelay) -> bool {
        self.rows.len() == other.rows.len()
            && self.width == other.width
            && other.next <= (other.rows.len() / other.width.max(1)).max(1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_delay_line_gives_back_each_value_its_latency_later() {
        let mut line = Delay::new(3, 0);
        let out: Vec<i32> = (1..=6).map(|v| line.push(v)).collect();
        assert_eq!(out, [0, 0, 0, 1, 2, 3]);
        assert_eq!(line.queued().copied().collect::<Vec<_>>(), [4, 5, 6]);
        let mut none = Delay::new(0, 0);
        assert_eq!(none.push(7), 7);

        let mut rows = RowDelay::new(2, 2);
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
