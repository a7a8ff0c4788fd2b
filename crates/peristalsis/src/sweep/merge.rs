//! Shards: `--shard K/M` runs the points with index ≡ K (mod M); [`merge`] joins the complete
//! shard directories of one sweep (same fingerprint, one split, every shard once) into the
//! CSV, or the directory, a single run writes.

use super::assemble::assemble;
use super::checkpoint::{CHECKPOINT, COPY, Done, MANIFEST, Manifest, read_checkpoint, record_into};
use super::plan::load;
use super::run::{Finished, finish};
use crate::output::write_atomic;
use crate::{Error, Result};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// `K/M`: this is shard K of M.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub k: usize,
    pub m: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || format!("`{s}` is not K/M with integers 0 ≤ K < M (e.g. 0/4 … 3/4)");
        let (k, m) = s.split_once('/').ok_or_else(bad)?;
        let k: usize = k.trim().parse().map_err(|_| bad())?;
        let m: usize = m.trim().parse().map_err(|_| bad())?;
        if m == 0 || k >= m {
            return Err(format!(
                "shard {k}/{m} does not exist: K counts from 0 and must be < M (shards of {m}: 0/{m} … {}/{m})",
                m.saturating_sub(1)
            ));
        }
        Ok(Shard { k, m })
    }
}

/// What [`merge`] produced.
#[derive(Debug)]
pub enum Merged {
    /// No output directory: the CSV a single run writes.
    Csv(String),
    /// Written into the output directory, as a single run writes it.
    Written(Box<Finished>),
}

/// Joins the shard directories `dirs` of one sweep (`peristalsis merge`): into `out` as a single
/// run would write it, or, without `out`, as the CSV text.
pub fn merge(dirs: &[PathBuf], out: Option<&Path>) -> Result<Merged> {
    let mut first: Option<(PathBuf, Manifest)> = None;
    let mut seen = BTreeMap::new();
    let mut done = BTreeMap::new();
    if dirs.is_empty() {
        return Err(Error::sweep("merge needs at least one shard directory"));
    }
    for dir in dirs {
        let m = Manifest::read(dir)?.ok_or_else(|| {
            Error::sweep(format!(
                "{} is not a sweep directory (no {MANIFEST})",
                dir.display()
            ))
        })?;
        let shard = m.shard.unwrap_or(Shard { k: 0, m: 1 });
        if let Some((d0, m0)) = &first {
            if m0.fingerprint != m.fingerprint || m0.points != m.points {
                return Err(Error::sweep(format!(
                    "{} and {} hold different sweeps (fingerprints {} and {}); refusing to merge them",
                    d0.display(),
                    dir.display(),
                    m0.fingerprint,
                    m.fingerprint
                )));
            }
            let m0s = m0.shard.unwrap_or(Shard { k: 0, m: 1 });
            if m0s.m != shard.m {
                return Err(Error::sweep(format!(
                    "{} is shard {}/{} but {} is shard {}/{}: shards of one split only",
                    d0.display(),
                    m0s.k,
                    m0s.m,
                    dir.display(),
                    shard.k,
                    shard.m
                )));
            }
        } else {
            first = Some((dir.clone(), m.clone()));
        }
        if !m.complete {
            return Err(Error::sweep(format!(
                "{} is incomplete (shard {}/{}): finish it with `peristalsis sweep FILE --out {} --shard {}/{} --resume`",
                dir.display(),
                shard.k,
                shard.m,
                dir.display(),
                shard.k,
                shard.m
            )));
        }
        if let Some(other) = seen.insert(shard.k, dir.clone()) {
            return Err(Error::sweep(format!(
                "{} and {} are both shard {}/{}",
                other.display(),
                dir.display(),
                shard.k,
                shard.m
            )));
        }
        let part = read_checkpoint(dir, m.points)?;
        done.extend(part.into_iter().filter(|(i, _)| i % shard.m == shard.k));
    }
    let (dir0, m0) = first.expect("at least one directory");
    let total = m0.shard.map(|s| s.m).unwrap_or(1);
    let missing: Vec<usize> = (0..total).filter(|k| !seen.contains_key(k)).collect();
    if !missing.is_empty() {
        return Err(Error::sweep(format!(
            "shards {missing:?} of {total} are missing; merge needs all of 0/{total} … {}/{total}",
            total - 1
        )));
    }
    if done.len() != m0.points {
        return Err(Error::sweep(format!(
            "the shards hold {} of {} points; their checkpoints are incomplete",
            done.len(),
            m0.points
        )));
    }
    let done: Done = done.into_iter().collect();
    // the copy of the sweep file in the first shard gives the axes and the columns
    let sweep = load(&dir0.join(COPY))?;
    if sweep.fingerprint != m0.fingerprint {
        return Err(Error::sweep(format!(
            "{} does not match the shards' fingerprint ({} vs {}); refusing to merge",
            dir0.join(COPY).display(),
            sweep.fingerprint,
            m0.fingerprint
        )));
    }
    match out {
        None => Ok(Merged::Csv(assemble(&sweep, &done)?)),
        Some(out) => {
            std::fs::create_dir_all(out)
                .map_err(|e| Error::io("cannot create output directory", out, e))?;
            if Manifest::read(out)?.is_some() {
                return Err(Error::sweep(format!(
                    "{} already holds a sweep ({MANIFEST}); choose another --out (nothing was overwritten)",
                    out.display()
                )));
            }
            let mut text = String::new();
            for (i, o) in &done {
                record_into(&mut text, *i, o);
            }
            write_atomic(out, CHECKPOINT, &text)?;
            write_atomic(out, COPY, &sweep.src.text)?;
            let manifest = Manifest {
                fingerprint: m0.fingerprint.clone(),
                points: m0.points,
                shard: None,
                complete: false,
            };
            let csv = assemble(&sweep, &done)?;
            finish(&sweep, &done, csv, out, None, &manifest, || Ok(()))
                .map(|f| Merged::Written(Box::new(f)))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shard_syntax() {
        assert_eq!("1/4".parse::<Shard>().unwrap(), Shard { k: 1, m: 4 });
        assert!("3/2".parse::<Shard>().is_err());
        assert!("2/2".parse::<Shard>().is_err());
        assert!("0/0".parse::<Shard>().is_err());
        assert!("a/b".parse::<Shard>().is_err());
    }
}
