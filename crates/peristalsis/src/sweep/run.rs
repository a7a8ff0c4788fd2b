//! Running a sweep: in memory ([`evaluate`], for `reproduce`), or into a directory ([`run`]):
//! the manifest and the copy of the file, the points in chunks on a rayon pool (each chunk
//! appended to the checkpoint), a resume that computes only the missing points, progress
//! through the [`Progress`] trait, and the CSV and heatmap data at the end.

use super::assemble::assemble;
use super::checkpoint::{
    CHECKPOINT, COPY, CSV, Done, MANIFEST, Manifest, Outcome, read_checkpoint, record_into,
};
use super::grid::text_of;
use super::heatmap::{Heatmap, heatmap_of};
use super::merge::Shard;
use super::plan::{Sweep, check_memory, from_source, load};
use crate::output::{write_atomic, write_temp};
use crate::scenario::Source;
use crate::{Error, Result};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Points a worker computes in a row (a share of a chunk).
const BLOCK: usize = 64;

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
    check_memory(&sweep, rayon::current_num_threads(), sweep.points())?;
    let results: Done = (0..sweep.points())
        .into_par_iter()
        .map_init(
            || sweep.base().clone(),
            |options, i| (i, sweep.outcome(options, i)),
        )
        .collect();
    let mut rows = Vec::with_capacity(results.len());
    for (i, o) in &results {
        match o {
            Ok(cells) => {
                let mut row = cells.to_map();
                for (axis, v) in sweep.axes.iter().zip(sweep.coordinates(*i)) {
                    row.insert(axis.name.clone(), text_of(v));
                }
                rows.push(row);
            }
            Err(e) => {
                return Err(Error::sweep(format!(
                    "{}: {}: {e}",
                    sweep.src.path.display(),
                    sweep.describe_point(*i)
                )));
            }
        }
    }
    Ok(Evaluated {
        csv: assemble(&sweep, &results)?,
        rows,
        heatmap: heatmap_of(&sweep, &results),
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
    /// Whether to stop: asked before each point, and the run then ends with [`Interrupted`]
    /// after writing the points already done to the checkpoint (`resume` finishes it). The
    /// points in flight complete first, so a stop takes at most the time of one point.
    fn cancelled(&self) -> bool {
        false
    }
}

/// A run stopped by [`Progress::cancelled`]: the points done are in the checkpoint.
#[derive(Debug)]
pub struct Interrupted {
    /// Points of this run in the checkpoint (done before and now).
    pub done: usize,
    /// Points this run computes in all.
    pub points: usize,
    pub dir: PathBuf,
}

impl std::fmt::Display for Interrupted {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "interrupted: {} of {} points are done in {}; resume to finish",
            self.done,
            self.points,
            self.dir.display()
        )
    }
}

impl std::error::Error for Interrupted {}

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
    run_sweep(load(file)?, o, progress)
}

/// [`run`] for a sweep given as text (e.g. built by a front end; its messages name
/// `src.path`, its relative paths resolve against `src.base_dir()`). Without `o.out` the
/// directory is [`default_out`] of `src.path`.
pub fn run_source(src: Source, o: &RunOptions, progress: &dyn Progress) -> Result<Finished> {
    run_sweep(from_source(src)?, o, progress)
}

fn run_sweep(sweep: Sweep, o: &RunOptions, progress: &dyn Progress) -> Result<Finished> {
    let file = sweep.src.path.clone();
    let file = file.as_path();
    let dir = o.out.clone().unwrap_or_else(|| default_out(file));
    let threads = match o.threads {
        Some(0) => {
            return Err(Error::invalid(
                None,
                "threads",
                "0 is not allowed: at least 1 thread",
            ));
        }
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
    std::fs::create_dir_all(&dir)
        .map_err(|e| Error::io("option --out: cannot create output directory", &dir, e))?;
    let existing = Manifest::read(&dir)?;
    match (&existing, o.resume) {
        (Some(m), true) => {
            if m.fingerprint != manifest.fingerprint || m.points != points {
                return Err(Error::sweep(format!(
                    "{} holds results of a different sweep (fingerprint {} vs {} of {}); refusing to mix them: use another --out",
                    dir.display(),
                    m.fingerprint,
                    manifest.fingerprint,
                    file.display()
                )));
            }
            if m.shard != o.shard {
                let show = |s: Option<Shard>| {
                    s.map(|s| format!("--shard {}/{}", s.k, s.m))
                        .unwrap_or_else(|| "no --shard".into())
                };
                return Err(Error::sweep(format!(
                    "{} was written with {}, not {}; resume it with the same shard",
                    dir.display(),
                    show(m.shard),
                    show(o.shard)
                )));
            }
        }
        (Some(_), false) => {
            return Err(Error::sweep(format!(
                "{} already holds a sweep ({MANIFEST}); pass --resume to finish it, or choose another --out (nothing was overwritten)",
                dir.display()
            )));
        }
        (None, _) => {
            if dir.join(CHECKPOINT).exists() {
                return Err(Error::sweep(format!(
                    "{} has a {CHECKPOINT} but no {MANIFEST}; refusing to guess whose it is",
                    dir.display()
                )));
            }
        }
    }
    let mine = |i: &usize| o.shard.is_none_or(|s| i % s.m == s.k);
    let mut resumed = read_checkpoint(&dir, points)?;
    resumed.retain(|i, _| mine(i));
    let todo: Vec<usize> = (0..points)
        .filter(|i| mine(i) && !resumed.contains_key(i))
        .collect();

    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::sweep(format!("cannot start {threads} threads: {e}")))?;
    if !todo.is_empty() {
        progress.start(todo.len());
    }
    let checkpoint = dir.join(CHECKPOINT);
    let open_log = || {
        std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&checkpoint)
            .map_err(|e| Error::io("cannot write", &checkpoint, e))
    };
    let joined = |h: std::thread::ScopedJoinHandle<'_, Result<()>>, what: &str| {
        h.join().unwrap_or_else(|_| {
            Err(Error::internal(format!(
                "the thread writing {what} panicked"
            )))
        })
    };
    std::thread::scope(|scope| {
        // a new run writes the copy of the file and the manifest (each synced to disk) while
        // the first points are computed; the checkpoint is created, and its lines appended,
        // only once both are written, so that a checkpoint never lacks its manifest
        let mut header = existing.is_none().then(|| {
            [
                scope.spawn(|| write_atomic(&dir, COPY, &sweep.src.text)),
                scope.spawn(|| write_atomic(&dir, MANIFEST, &manifest.to_json(&sweep))),
            ]
        });
        let mut log = None;
        let mut last_sync = std::time::Instant::now();
        let mut done: Done = Vec::with_capacity(resumed.len() + todo.len());
        let mut pending = String::new();
        for chunk in todo.chunks(sweep.checkpoint_every.max(1)) {
            // blocks of points on the pool, each computed in order with one copy of the typed
            // options (a point's axes set on it) and its checkpoint lines written as it goes;
            // the blocks come back in order
            let blocks: Vec<(Done, String)> = pool.install(|| {
                chunk
                    .par_chunks(BLOCK)
                    .map_init(
                        || sweep.base().clone(),
                        |options, block| {
                            let mut results = Vec::with_capacity(block.len());
                            let mut lines = String::with_capacity(48 * block.len());
                            for &i in block {
                                // a cancelled run skips the points not started
                                if progress.cancelled() {
                                    break;
                                }
                                let o = sweep.outcome(options, i);
                                record_into(&mut lines, i, &o);
                                progress.point_done();
                                results.push((i, o));
                            }
                            (results, lines)
                        },
                    )
                    .collect()
            });
            for (results, lines) in blocks {
                pending.push_str(&lines);
                done.extend(results);
            }
            if header
                .as_ref()
                .is_some_and(|h| h.iter().all(|t| t.is_finished()))
            {
                for h in header.take().expect("the threads") {
                    joined(h, MANIFEST)?;
                }
            }
            if header.is_none() {
                let f = match &mut log {
                    Some(f) => f,
                    None => log.insert(open_log()?),
                };
                f.write_all(pending.as_bytes())
                    .map_err(|e| Error::io("cannot write", &checkpoint, e))?;
                pending.clear();
                if last_sync.elapsed().as_secs_f64() > 2.0 {
                    f.sync_data()
                        .map_err(|e| Error::io("cannot write", &checkpoint, e))?;
                    last_sync = std::time::Instant::now();
                }
            }
            if progress.cancelled() {
                // the points done so far reach the checkpoint (after its manifest), then stop
                for h in header.take().into_iter().flatten() {
                    joined(h, MANIFEST)?;
                }
                let f = match &mut log {
                    Some(f) => f,
                    None => log.insert(open_log()?),
                };
                f.write_all(pending.as_bytes())
                    .map_err(|e| Error::io("cannot write", &checkpoint, e))?;
                f.sync_data()
                    .map_err(|e| Error::io("cannot write", &checkpoint, e))?;
                return Err(Interrupted {
                    done: resumed.len() + done.len(),
                    points: resumed.len() + todo.len(),
                    dir: dir.clone(),
                }
                .into());
            }
        }
        for h in header.take().into_iter().flatten() {
            joined(h, MANIFEST)?;
        }
        let mut log = match log {
            Some(f) => f,
            None => open_log()?,
        };
        log.write_all(pending.as_bytes())
            .map_err(|e| Error::io("cannot write", &checkpoint, e))?;
        progress.finish();
        if !resumed.is_empty() {
            done.extend(resumed);
            done.sort_unstable_by_key(|(i, _)| *i);
        }
        // the checkpoint's last lines reach the disk while the CSV is made and written; the
        // manifest says "complete" only after both
        let synced = scope.spawn(move || {
            log.sync_data()
                .map_err(|e| Error::io("cannot write", CHECKPOINT, e))
        });
        let csv = pool.install(|| assemble(&sweep, &done))?;
        finish(&sweep, &done, csv, &dir, o.shard, &manifest, || {
            joined(synced, CHECKPOINT)
        })
    })
}

/// Writes `csv` (the CSV of `done`), marks the manifest complete (once `synced`, what must be
/// on disk before, returns) and says what was written. The complete manifest is written and
/// synced while the CSV is, and renamed into place after it.
pub(super) fn finish(
    sweep: &Sweep,
    done: &[(usize, Outcome)],
    csv: String,
    dir: &Path,
    shard: Option<Shard>,
    manifest: &Manifest,
    synced: impl FnOnce() -> Result<()>,
) -> Result<Finished> {
    let complete = Manifest {
        complete: true,
        ..manifest.clone()
    }
    .to_json(sweep);
    let (manifest_done, heatmap) = std::thread::scope(|scope| {
        let m = scope.spawn(|| write_temp(dir, MANIFEST, &complete));
        let heatmap = scope.spawn(|| {
            if shard.is_none() {
                heatmap_of(sweep, done)
            } else {
                None
            }
        });
        write_atomic(dir, CSV, &csv)?;
        synced()?;
        let m = m.join().unwrap_or_else(|_| {
            Err(Error::internal(format!(
                "the thread writing {MANIFEST} panicked"
            )))
        })?;
        let heatmap = heatmap
            .join()
            .map_err(|_| Error::internal("the thread making the heatmap panicked"))?;
        Ok::<_, Error>((m, heatmap))
    })?;
    let heatmap_missing = (shard.is_none() && sweep.axes.len() == 2 && heatmap.is_none())
        .then(|| sweep.heatmap.clone());
    manifest_done.commit()?;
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::src;

    /// The columns of `csv` by header name.
    fn columns(csv: &str) -> BTreeMap<String, Vec<String>> {
        let mut lines = csv.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        let mut out: BTreeMap<String, Vec<String>> = BTreeMap::new();
        for line in lines {
            for (h, cell) in header.iter().zip(line.split(',')) {
                out.entry(h.to_string()).or_default().push(cell.to_string());
            }
        }
        out
    }

    /// A sweep with `[sweep] outputs` writes the axes and those columns, in their order, each
    /// equal to the same column of the sweep without it, bit for bit.
    fn same_columns(text: &str, outputs: &[&str]) {
        let full = evaluate(src(text)).unwrap();
        let list: Vec<String> = outputs.iter().map(|o| format!("\"{o}\"")).collect();
        let selected = format!("{text}\n[sweep]\noutputs = [{}]\n", list.join(", "));
        let some = evaluate(src(&selected)).unwrap();
        let header = some.csv.lines().next().unwrap().to_string();
        let (f, s) = (columns(&full.csv), columns(&some.csv));
        assert_eq!(header.split(',').count(), 2 + outputs.len(), "{header}");
        assert!(header.ends_with(&outputs.join(",")), "{header}");
        for name in header.split(',') {
            assert_eq!(s[name], f[name], "column {name}");
        }
        assert_eq!(s["segments"].len(), full.rows.len());
    }

    #[test]
    fn selected_columns_equal_the_full_sweeps() {
        // finite gaits: the eigenpair and the IPD fit without the nonlinear check, and the
        // nonlinear check alone
        let finite = "command = \"gait\"\nlength = 1.0\np = 5\n[grid]\nsegments = { range = [3, 12] }\nw = [0.0, 0.1, 10.0]\n";
        same_columns(finite, &["eigenvalue", "ipd.rho", "residual"]);
        same_columns(finite, &["nonlinear_displacement_per_period", "harmonic"]);
        // a band alone
        same_columns(
            &finite
                .replace("p = 5", "p = 5\nband = 2")
                .replace("[3, 12]", "[4, 12]"),
            &["band.gap_after"],
        );
        // a simulate sweep (computed whole, written in part)
        let simulate = "command = \"simulate\"\nlength = 1.0\np = 3\namplitude = 0.1\nperiod = 1.0\nperiods = 2\n[grid]\nsegments = [3, 5]\nphase-step = [0.5, 1.0]\n";
        same_columns(
            simulate,
            &["quadrature_displacement_per_period", "direction"],
        );
    }

    /// The Figure 10 sweep as shipped (`outputs = ["wavenumber"]`, the closed form) writes the
    /// wavenumbers of the sweep of every output (the FFT path), at all 49 600 points.
    #[test]
    fn the_figure_10_wavenumbers_are_the_full_sweeps() {
        let shipped = include_str!("../../../../configs/fig10_wavenumber_map.toml");
        assert!(shipped.contains("outputs = [\"wavenumber\"]"));
        let all = shipped.replace("outputs = [\"wavenumber\"]", "");
        let (fast, full) = (
            evaluate(src(shipped)).unwrap(),
            evaluate(src(&all)).unwrap(),
        );
        let (f, s) = (columns(&full.csv), columns(&fast.csv));
        assert_eq!(s.len(), 3);
        for name in ["segments", "w", "wavenumber"] {
            assert_eq!(s[name], f[name], "column {name}");
        }
        assert_eq!(s["wavenumber"].len(), 248 * 200);
        assert_eq!(fast.heatmap.unwrap().values, full.heatmap.unwrap().values);
    }

    /// Near a tie of two modes the closed form cannot decide beyond the FFT path's rounding:
    /// the wavenumber then comes from the gait itself. Found here by bisecting w for the tie of
    /// the closed forms of two neighbouring modes at N = 20 (μ_2 = μ_3).
    #[test]
    fn near_ties_take_the_full_computation() {
        use peristalsis_optim::periodic::mode_closed_forms;
        let (n, p) = (20, 100.0);
        let gap = |w: f64| {
            let m = |k| {
                let (v, g) = mode_closed_forms(n, 1.0, p, w, false, k);
                (v / g).abs()
            };
            m(2) - m(3)
        };
        // μ_3 > μ_2 at small w, μ_2 > μ_3 at large w
        let (mut lo, mut hi) = (1e-3, 10.0);
        assert!(gap(lo) < 0.0 && gap(hi) > 0.0);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if gap(mid) < 0.0 { lo = mid } else { hi = mid }
        }
        let mut ws = vec![lo, lo * (1.0 - 1e-9), hi * (1.0 + 1e-9)];
        if hi != lo {
            ws.push(hi);
        }
        let ws: Vec<String> = ws.iter().map(|w| format!("{w:?}")).collect();
        let text = format!(
            "command = \"gait\"\nperiodic = true\nlength = 1.0\np = 100\n[grid]\nsegments = [{n}, {}]\nw = [{}]\n",
            n + 1,
            ws.join(", ")
        );
        same_columns(&text, &["wavenumber"]);
        same_columns(&text, &["wavenumber", "wavenumber_formula"]);
        // and the fast path falls back there
        let t: toml::Table = toml::from_str(&format!(
            "segments = {n}\nlength = 1.0\np = 100\nperiodic = true\nw = {lo:?}\n"
        ))
        .unwrap();
        let o =
            super::super::point::Options::parse(super::super::command::Command::Gait, &t).unwrap();
        use crate::gait::counters::PERIODIC_GAITS;
        let before = PERIODIC_GAITS.with(|c| c.get());
        let want = crate::want::Want::only(vec!["wavenumber".into()]);
        o.cells(&src(""), &want, &["wavenumber".into()]).unwrap();
        assert_eq!(PERIODIC_GAITS.with(|c| c.get()), before + 1);
    }

    /// A run stopped through `Progress::cancelled` keeps the points it finished in the
    /// checkpoint, writes no CSV, ends with `Interrupted`, and a resume completes it to the
    /// CSV of an uninterrupted run, byte for byte.
    #[test]
    fn a_cancelled_run_resumes_to_the_same_csv() {
        use std::sync::atomic::{AtomicUsize, Ordering::Relaxed};
        struct StopAfter(AtomicUsize, usize);
        impl Progress for StopAfter {
            fn point_done(&self) {
                self.0.fetch_add(1, Relaxed);
            }
            fn cancelled(&self) -> bool {
                self.0.load(Relaxed) >= self.1
            }
        }
        let text = "command = \"gait\"\nlength = 1.0\np = 100\nw = 1.0\n[grid]\n\
                    segments = { range = [3, 40] }\n[sweep]\ncheckpoint-every = 5\n";
        let dir = tempfile::tempdir().unwrap();
        let o = |sub: &str, resume| RunOptions {
            out: Some(dir.path().join(sub)),
            resume,
            shard: None,
            threads: Some(2),
        };
        let whole = run_source(src(text), &o("whole", false), &Silent).unwrap();
        let e = run_source(
            src(text),
            &o("cut", false),
            &StopAfter(AtomicUsize::new(0), 7),
        )
        .unwrap_err();
        let Error::Interrupted(i) = &e else {
            panic!("an Interrupted error: {e:#}")
        };
        assert!(i.done >= 7 && i.done < 38 && i.points == 38, "{i}");
        let cut = dir.path().join("cut");
        assert!(!cut.join(CSV).exists());
        let log = std::fs::read_to_string(cut.join(CHECKPOINT)).unwrap();
        assert_eq!(log.lines().count(), i.done);
        let resumed = run_source(src(text), &o("cut", true), &Silent).unwrap();
        assert_eq!(
            std::fs::read(&resumed.csv).unwrap(),
            std::fs::read(&whole.csv).unwrap()
        );
    }
}
