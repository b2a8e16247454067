//! Tables loaded in place: what a firmware with a few hundred bytes of SRAM uses instead of
//! [`ChaserBrain::load_tables`], whose two tables (84 bytes) pass by value over the stack.

use super::{ChaserBrain, TargetBrain};

impl ChaserBrain {
    /// [`load_tables`](Self::load_tables) entry by entry, in place: `value(i)` is entry `i` of
    /// the avoidance table (`i` < 48, state-major) and then of the follow table (48 ≤ `i` <
    /// 84), the order of a table image on the wire; values are clamped to `Q_MAX`. The
    /// learning history is forgotten, as with `load_tables`.
    pub fn load_tables_with(&mut self, mut value: impl FnMut(usize) -> u8) {
        let n = self.avoider.table.rows().as_flattened().len();
        self.avoider.table.fill_with(&mut value);
        self.follow.fill_with(|i| value(n.saturating_add(i)));
        self.segment = None;
    }
}

impl TargetBrain {
    /// [`load_table`](Self::load_table) entry by entry, in place (`value(i)` for `i` < 48,
    /// state-major; clamped to `Q_MAX`).
    pub fn load_table_with(&mut self, value: impl FnMut(usize) -> u8) {
        self.avoider.table.fill_with(value);
        self.segment = None;
    }
}

#[cfg(test)]
mod tests {
    use crate::{ChaserBrain, QTable, TargetBrain};

    #[test]
    fn loading_in_place_is_loading_by_value() {
        let v = |i: usize| (i as u8).wrapping_mul(37);
        let mut rows_a = [[0_u8; 3]; 16];
        let mut rows_f = [[0_u8; 4]; 9];
        for (i, x) in rows_a.as_flattened_mut().iter_mut().enumerate() {
            *x = v(i);
        }
        for (i, x) in rows_f.as_flattened_mut().iter_mut().enumerate() {
            *x = v(48 + i);
        }
        let (a, f) = (QTable::from_rows(rows_a), QTable::from_rows(rows_f));
        let mut by_value = ChaserBrain::new(3, QTable::zeroed(), QTable::zeroed());
        let mut in_place = by_value;
        by_value.load_tables(a, f);
        in_place.load_tables_with(v);
        assert_eq!(in_place, by_value);
        let mut t = TargetBrain::new(5, QTable::zeroed());
        let mut u = t;
        t.load_table(a);
        u.load_table_with(v);
        assert_eq!(t, u);
    }
}
