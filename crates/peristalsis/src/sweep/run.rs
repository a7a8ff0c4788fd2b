//! Running a sweep: in memory ([`evaluate`], for `reproduce`), or into a directory ([`run`]):
//! the manifest and the copy of the file, the points in chunks on a rayon pool (each chunk
//! appended to the checkpoint), a resume that computes only the missing points, progress
//! through the [`Progress`] trait, and the CSV and heatmap data at the end.

use super::assemble::assemble;
use super::checkpoint::{
    CHECKPOINT, COPY, CSV, MANIFEST, Manifest, Outcome, read_checkpoint, record,
};
use super::grid::text_of;
use super::heatmap::{Heatmap, heatmap_of};
use super::merge::Shard;
use super::plan::{Sweep, check_memory, from_source, load};
use crate::output::write_atomic;
use crate::scenario::Source;
use anyhow::{Context, Result, anyhow, bail};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

/// A sweep run in memory (no checkpoint, no files), for `reproduce`.
pub struct Evaluated {
    /// `sweep.csv` as a file run would write it.
    pub csv: String,
    /// Per point, in grid order: the axis values and then the outputs, by column name.
    pub rows: Vec<BTreeMap<String, String>>,
    /// The heatmap of a 2D grid.
    pub heatmap: Option<Heatmap>,
}

/// Runs the sweep text `src` in the current rayon pool. A failed point is an error here: the
/// embedded sweeps of `reproduce` must succeed everywhere.
pub fn evaluate(src: Source) -> Result<Evaluated> {
    let sweep = from_source(src)?;
    let results: Vec<(usize, Outcome)> = (0..sweep.points())
        .into_par_iter()
        .map(|i| {
            let o = sweep
                .command
                .evaluate(&sweep.table_at(i), &sweep.src)
                .map_err(|e| format!("{e:#}"));
            (i, o)
        })
        .collect();
    let mut rows = Vec::with_capacity(results.len());
    for (i, o) in &results {
        match o {
            Ok(cells) => {
                let mut row = cells.clone();
                for (axis, v) in sweep.axes.iter().zip(sweep.coordinates(*i)) {
                    row.insert(axis.name.clone(), text_of(v));
                }
                rows.push(row);
            }
            Err(e) => bail!(
                "{}: {}: {e}",
                sweep.src.path.display(),
                sweep.describe_point(*i)
            ),
        }
    }
    let done: BTreeMap<usize, Outcome> = results.into_iter().collect();
    Ok(Evaluated {
        csv: assemble(&sweep, &done)?,
        rows,
        heatmap: heatmap_of(&sweep, &done),
    })
}

/// Progress of a sweep, reported from the worker threads as points complete.
pub trait Progress: Sync {
    /// `total` points are about to be computed (after a resume, only the missing ones).
    fn start(&self, _total: usize) {}
    /// One more point is done.
    fn point_done(&self) {}
    /// Every point is done (the CSV is then written).
    fn finish(&self) {}
}

/// No progress reports.
pub struct Silent;
impl Progress for Silent {}

/// How a sweep file is run.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Output directory [default: `out/<file stem>`, see [`default_out`]].
    pub out: Option<PathBuf>,
    /// Finish an interrupted sweep in `out`.
    pub resume: bool,
    /// Run only the points whose index is K modulo M.
    pub shard: Option<Shard>,
    /// Worker threads [default: one per core].
    pub threads: Option<usize>,
}

/// What a finished sweep wrote.
#[derive(Debug, Clone)]
pub struct Finished {
    /// The output directory.
    pub dir: PathBuf,
    /// `dir/sweep.csv`.
    pub csv: PathBuf,
    /// Points in the CSV.
    pub points: usize,
    /// The heatmap of a 2D grid (unsharded runs only; the front end draws it into `dir`).
    pub heatmap: Option<Heatmap>,
    /// The heatmap's column, when the grid is 2D but no point has a number there.
    pub heatmap_missing: Option<String>,
    /// Points that failed, in grid order, with the point described and the message; the CSV
    /// holds them with the message in its `error` column.
    pub failed: Vec<String>,
}

impl Finished {
    /// `Err(PointsFailed)` when points failed (the CSV is written either way).
    pub fn into_result(self) -> Result<Self> {
        match self.failed.first() {
            Some(first) => Err(PointsFailed {
                failed: self.failed.len(),
                total: self.points,
                csv: self.csv.clone(),
                first: first.clone(),
            }
            .into()),
            None => Ok(self),
        }
    }
}

/// The default output directory of the sweep file `file`: `out/<file stem>`.
pub fn default_out(file: &Path) -> PathBuf {
    let stem = file
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| "sweep".into());
    PathBuf::from("out").join(stem)
}

/// Runs the sweep file `file` as `peristalsis sweep` does: checks it whole, then computes the
/// points (in parallel, checkpointed after every chunk), writes `sweep.csv` in grid order and
/// marks the manifest complete. Points that fail are recorded in [`Finished::failed`].
pub fn run(file: &Path, o: &RunOptions, progress: &dyn Progress) -> Result<Finished> {
    let sweep = load(file)?;
    let dir = o.out.clone().unwrap_or_else(|| default_out(file));
    let threads = match o.threads {
        Some(0) => bail!("option --threads: 0 is not allowed: at least 1 thread"),
        Some(t) => t,
        None => std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1),
    };
    let points = sweep.points();
    // before any file is written: the points this run computes, `threads` of them at once
    let mine_count = match o.shard {
        Some(sh) => points.saturating_sub(sh.k).div_ceil(sh.m),
        None => points,
    };
    check_memory(&sweep, threads, mine_count)?;
    let manifest = Manifest {
        fingerprint: sweep.fingerprint.clone(),
        points,
        shard: o.shard,
        complete: false,
    };
    std::fs::create_dir_all(&dir).with_context(|| {
        format!(
            "option --out: cannot create output directory {}",
            dir.display()
        )
    })?;
    let existing = Manifest::read(&dir)?;
    match (&existing, o.resume) {
        (Some(m), true) => {
            if m.fingerprint != manifest.fingerprint || m.points != points {
                bail!(
                    "{} holds results of a different sweep (fingerprint {} vs {} of {}); refusing to mix them: use another --out",
                    dir.display(),
                    m.fingerprint,
                    manifest.fingerprint,
                    file.display()
                );
            }
            if m.shard != o.shard {
                let show = |s: Option<Shard>| {
                    s.map(|s| format!("--shard {}/{}", s.k, s.m))
                        .unwrap_or_else(|| "no --shard".into())
                };
                bail!(
                    "{} was written with {}, not {}; resume it with the same shard",
                    dir.display(),
                    show(m.shard),
                    show(o.shard)
                );
            }
        }
        (Some(_), false) => bail!(
            "{} already holds a sweep ({MANIFEST}); pass --resume to finish it, or choose another --out (nothing was overwritten)",
            dir.display()
        ),
        (None, _) => {
            if dir.join(CHECKPOINT).exists() {
                bail!(
                    "{} has a {CHECKPOINT} but no {MANIFEST}; refusing to guess whose it is",
                    dir.display()
                );
            }
            write_atomic(&dir, COPY, &sweep.src.text)?;
            write_atomic(&dir, MANIFEST, &manifest.to_json(&sweep))?;
        }
    }
    let mine = |i: &usize| o.shard.is_none_or(|s| i % s.m == s.k);
    let mut done = read_checkpoint(&dir, points)?;
    done.retain(|i, _| mine(i));
    let todo: Vec<usize> = (0..points)
        .filter(|i| mine(i) && !done.contains_key(i))
        .collect();

    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| anyhow!("cannot start {threads} threads: {e}"))?;
    if !todo.is_empty() {
        progress.start(todo.len());
    }
    let mut log = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(dir.join(CHECKPOINT))
        .with_context(|| format!("cannot write {}", dir.join(CHECKPOINT).display()))?;
    let mut last_sync = std::time::Instant::now();
    for chunk in todo.chunks(sweep.checkpoint_every.max(1)) {
        let results: Vec<(usize, Outcome)> = pool.install(|| {
            chunk
                .par_iter()
                .map(|&i| {
                    let o = sweep
                        .command
                        .evaluate(&sweep.table_at(i), &sweep.src)
                        .map_err(|e| format!("{e:#}"));
                    progress.point_done();
                    (i, o)
                })
                .collect()
        });
        let mut text = String::new();
        for (i, o) in &results {
            text.push_str(&record(*i, o));
        }
        log.write_all(text.as_bytes())
            .with_context(|| format!("cannot write {}", dir.join(CHECKPOINT).display()))?;
        if last_sync.elapsed().as_secs_f64() > 2.0 {
            log.sync_data()?;
            last_sync = std::time::Instant::now();
        }
        done.extend(results);
    }
    log.sync_data()?;
    progress.finish();
    finish(&sweep, &done, &dir, o.shard, &manifest)
}

/// Writes the CSV, marks the manifest complete and says what was written.
pub(super) fn finish(
    sweep: &Sweep,
    done: &BTreeMap<usize, Outcome>,
    dir: &Path,
    shard: Option<Shard>,
    manifest: &Manifest,
) -> Result<Finished> {
    let csv = assemble(sweep, done)?;
    write_atomic(dir, CSV, &csv)?;
    let heatmap = if shard.is_none() {
        heatmap_of(sweep, done)
    } else {
        None
    };
    let heatmap_missing = (shard.is_none() && sweep.axes.len() == 2 && heatmap.is_none())
        .then(|| sweep.heatmap.clone());
    let complete = Manifest {
        complete: true,
        ..manifest.clone()
    };
    write_atomic(dir, MANIFEST, &complete.to_json(sweep))?;
    let failed = done
        .iter()
        .filter_map(|(i, o)| {
            o.as_ref()
                .err()
                .map(|e| format!("{}: {e}", sweep.describe_point(*i)))
        })
        .collect();
    Ok(Finished {
        dir: dir.to_path_buf(),
        csv: dir.join(CSV),
        points: done.len(),
        heatmap,
        heatmap_missing,
        failed,
    })
}

/// A sweep that ran to the end with points that failed: its CSV is written (the failed points'
/// messages in the `error` column); the command line exits with status 3.
#[derive(Debug)]
pub struct PointsFailed {
    pub failed: usize,
    pub total: usize,
    pub csv: PathBuf,
    /// The first failed point and its message.
    pub first: String,
}

impl std::fmt::Display for PointsFailed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} of {} points failed; {} is written, with their messages in the `error` column; the first, {}",
            self.failed,
            self.total,
            self.csv.display(),
            self.first
        )
    }
}

impl std::error::Error for PointsFailed {}
