//! A bounded channel of one that keeps the newest: the grab thread never waits for `poll`,
//! and `poll` never works on a stale image when a newer one is there.

use std::sync::Mutex;

#[derive(Debug)]
pub(super) struct Latest<T> {
    slot: Mutex<Option<T>>,
}

impl<T> Default for Latest<T> {
    fn default() -> Self {
        Self {
            slot: Mutex::new(None),
        }
    }
}

impl<T> Latest<T> {
    /// Puts `value` in; true when it replaced one nobody had taken.
    pub fn put(&self, value: T) -> bool {
        let mut g = self.slot.lock().unwrap_or_else(|e| e.into_inner());
        g.replace(value).is_some()
    }

    pub fn take(&self) -> Option<T> {
        self.slot.lock().unwrap_or_else(|e| e.into_inner()).take()
    }
}
