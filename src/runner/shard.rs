//! Shards: a deterministic split of every per-sample stage's samples over N machines
//! (`run --shard K/N`, K from 1 to N). A sample belongs to the shard that wins its rendezvous
//! hash (highest random weight): it depends on the sample id alone, so growing the dataset moves
//! no sample, and going from N to N + 1 shards moves only the samples the new shard wins (about
//! 1/(N + 1) of them).

use anyhow::{bail, Context};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Shard {
    /// 1-based.
    pub index: u32,
    pub count: u32,
}

impl Shard {
    /// Parses `K/N` with 1 <= K <= N <= 10000.
    pub fn parse(text: &str) -> anyhow::Result<Self> {
        let (k, n) = text
            .split_once('/')
            .with_context(|| format!("--shard {text:?}: write K/N, e.g. 2/4"))?;
        let parse = |s: &str| -> anyhow::Result<u32> {
            s.trim()
                .parse()
                .with_context(|| format!("--shard {text:?}: {s:?} is not a whole number"))
        };
        let (index, count) = (parse(k)?, parse(n)?);
        if count == 0 || count > 10_000 || index == 0 || index > count {
            bail!("--shard {text:?}: K must be within 1..=N and N within 1..=10000");
        }
        Ok(Self { index, count })
    }

    /// Whether `sample_id` belongs to this shard.
    pub fn owns(&self, sample_id: &str) -> bool {
        owner(sample_id, self.count) == self.index
    }

    /// The name of this shard's ledger parts and table partitions: `shard-0002-of-0004`.
    pub fn part_name(&self) -> String {
        format!("shard-{:04}-of-{:04}", self.index, self.count)
    }

    /// The shard of a part name written by [`Shard::part_name`].
    pub fn from_part_name(name: &str) -> Option<Self> {
        let rest = name.strip_prefix("shard-")?;
        let (k, n) = rest.split_once("-of-")?;
        let s = Self {
            index: k.parse().ok()?,
            count: n.parse().ok()?,
        };
        (s.index >= 1 && s.index <= s.count).then_some(s)
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// The shard (1..=count) that owns `sample_id`: the one with the highest hash of (id, shard).
pub fn owner(sample_id: &str, count: u32) -> u32 {
    let weight = |k: u32| -> u64 {
        let mut h = blake3::Hasher::new();
        h.update(b"garmentgen shard v1\0");
        h.update(sample_id.as_bytes());
        h.update(b"\0");
        h.update(&k.to_le_bytes());
        u64::from_le_bytes(h.finalize().as_bytes()[..8].try_into().expect("8 bytes"))
    };
    (1..=count.max(1))
        .max_by_key(|&k| (weight(k), k))
        .unwrap_or(1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_split_evenly_and_move_little_when_one_is_added() {
        let ids: Vec<String> = (0..4000).map(|i| format!("design_{i:05}_mean")).collect();
        let mut counts = [0usize; 4];
        for id in &ids {
            counts[owner(id, 4) as usize - 1] += 1;
        }
        for c in counts {
            assert!((850..=1150).contains(&c), "{counts:?}");
        }
        // 4 -> 5 shards: only the samples the new shard wins move, about a fifth
        let moved: Vec<&String> = ids
            .iter()
            .filter(|id| owner(id, 4) != owner(id, 5))
            .collect();
        assert!(moved.iter().all(|id| owner(id, 5) == 5));
        assert!((600..=1000).contains(&moved.len()), "{}", moved.len());
        // every sample has exactly one owner
        for id in ids.iter().take(100) {
            let owners = (1..=4)
                .filter(|&k| Shard { index: k, count: 4 }.owns(id))
                .count();
            assert_eq!(owners, 1);
        }
    }

    #[test]
    fn parse_and_part_names_round_trip() {
        let s = Shard::parse("2/4").unwrap();
        assert_eq!((s.index, s.count), (2, 4));
        assert_eq!(Shard::from_part_name(&s.part_name()), Some(s));
        for bad in ["0/4", "5/4", "2", "a/4", "1/0"] {
            assert!(Shard::parse(bad).is_err(), "{bad}");
        }
    }
}
