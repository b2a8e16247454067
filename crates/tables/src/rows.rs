//! A [`QTable`] inside another serialised value (a lab result, a shard file) as its bare rows,
//! `[[q, q, q], …]`: `#[serde(with = "teachbots_tables::rows")]` on a table field,
//! `#[serde(with = "teachbots_tables::rows::each")]` on a `Vec` of tables.
//!
//! The brain is `no_std` and knows no serde, so the format lives here. Reading checks what
//! [`QTable::from_rows`] would otherwise hide: a table with rows or actions missing (it would
//! be padded) or a value above [`Q_MAX`] (it would be clamped) is an error.

use serde::de::Error as _;
use serde::{Deserialize, Deserializer, Serializer};
use teachbots_brain::{Q_MAX, QTable};

/// Write `t` as its rows.
pub fn serialize<S: Serializer, const N: usize, const A: usize>(
    t: &QTable<N, A>,
    s: S,
) -> Result<S::Ok, S::Error> {
    s.collect_seq(t.rows().iter().map(|r| r.as_slice()))
}

/// Read a table from its rows: exactly `N` rows of `A` values, each at most [`Q_MAX`].
pub fn deserialize<'de, D: Deserializer<'de>, const N: usize, const A: usize>(
    d: D,
) -> Result<QTable<N, A>, D::Error> {
    let rows = Vec::<Vec<u8>>::deserialize(d)?;
    table(&rows).map_err(D::Error::custom)
}

fn table<const N: usize, const A: usize>(rows: &[Vec<u8>]) -> Result<QTable<N, A>, String> {
    if rows.len() != N {
        return Err(format!(
            "a table of {N} states has {} rows here",
            rows.len()
        ));
    }
    let mut q = [[0; A]; N];
    for (s, (to, from)) in q.iter_mut().zip(rows).enumerate() {
        if from.len() != A {
            return Err(format!(
                "row {s} of a table of {A} actions has {} values",
                from.len()
            ));
        }
        if let Some(v) = from.iter().find(|&&v| v > Q_MAX) {
            return Err(format!(
                "row {s} holds {v}, above the largest Q-value {Q_MAX}"
            ));
        }
        to.copy_from_slice(from);
    }
    Ok(QTable::from_rows(q))
}

/// The same for a `Vec` of tables (one per robot).
pub mod each {
    use super::*;

    /// Write each table as its rows.
    pub fn serialize<S: Serializer, const N: usize, const A: usize>(
        v: &[QTable<N, A>],
        s: S,
    ) -> Result<S::Ok, S::Error> {
        s.collect_seq(
            v.iter()
                .map(|t| t.rows().iter().map(|r| r.as_slice()).collect::<Vec<_>>()),
        )
    }

    /// Read each table from its rows.
    pub fn deserialize<'de, D: Deserializer<'de>, const N: usize, const A: usize>(
        d: D,
    ) -> Result<Vec<QTable<N, A>>, D::Error> {
        let tables = Vec::<Vec<Vec<u8>>>::deserialize(d)?;
        tables
            .iter()
            .enumerate()
            .map(|(i, rows)| table(rows).map_err(|e| D::Error::custom(format!("table {i}: {e}"))))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use serde::{Deserialize, Serialize};
    use teachbots_brain::{AvoidTable, FollowTable, QTable};

    #[derive(Debug, PartialEq, Serialize, Deserialize)]
    struct Holder {
        #[serde(with = "super")]
        follow: FollowTable,
        #[serde(with = "super::each")]
        avoid: Vec<AvoidTable>,
    }

    fn holder() -> Holder {
        let mut f = [[0; 4]; 9];
        f[8] = [1, 2, 3, 240];
        let mut a = [[7; 3]; 16];
        a[0] = [0, 1, 2];
        Holder {
            follow: QTable::from_rows(f),
            avoid: vec![QTable::from_rows(a), AvoidTable::zeroed()],
        }
    }

    /// The same JSON as the bare rows (`Vec<[u8; A]>`), and back.
    #[test]
    fn a_table_is_written_as_its_rows_and_read_back() {
        let h = holder();
        let text = serde_json::to_string(&h).unwrap();
        let rows = serde_json::json!({
            "follow": h.follow.rows().to_vec(),
            "avoid": h.avoid.iter().map(|t| t.rows().to_vec()).collect::<Vec<_>>(),
        });
        assert_eq!(
            serde_json::from_str::<serde_json::Value>(&text).unwrap(),
            rows
        );
        assert_eq!(serde_json::from_str::<Holder>(&text).unwrap(), h);
    }

    #[test]
    fn a_wrong_shape_or_value_is_refused() {
        let good = serde_json::to_value(holder()).unwrap();
        type Edit = fn(&mut serde_json::Value);
        let cases: [(&str, Edit); 4] = [
            ("a table of 9 states has 8 rows here", |v| {
                v["follow"].as_array_mut().unwrap().pop();
            }),
            ("row 3 of a table of 4 actions has 3 values", |v| {
                v["follow"][3].as_array_mut().unwrap().pop();
            }),
            ("row 8 holds 241, above the largest Q-value 240", |v| {
                v["follow"][8][3] = 241.into();
            }),
            ("table 1: a table of 16 states has 17 rows here", |v| {
                v["avoid"][1].as_array_mut().unwrap().push([0, 0, 0].into());
            }),
        ];
        for (says, edit) in cases {
            let mut v = good.clone();
            edit(&mut v);
            let e = serde_json::from_value::<Holder>(v).unwrap_err().to_string();
            assert!(e.contains(says), "expected {says:?} in {e:?}");
        }
    }
}
