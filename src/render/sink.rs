//! Where a render's files go: an output folder claimed with a lock file, frames encoded
//! and written on their own thread (PNG, a data.csv row per frame as it goes, a streamed
//! GIF), a bounded queue in between, and nothing ever half-written.

use crate::output::write_atomic;
use anyhow::{Context, Result, bail};
use image::RgbaImage;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Name of the lock file a render keeps in its output folder while it runs.
pub const LOCK_FILE: &str = ".elastica-render.lock";

/// Frames waiting for the writer thread at most (the renderer blocks beyond this).
pub const QUEUE_FRAMES: usize = 4;

/// An output folder held by this render; the lock file goes when this is dropped.
#[derive(Debug)]
pub struct ClaimedDir {
    lock: PathBuf,
    /// Files of an earlier render that `--force` will remove (`remove_stale`).
    stale: Vec<PathBuf>,
    /// Files of an earlier render that were removed.
    pub removed: usize,
}

impl ClaimedDir {
    /// Removes the earlier render's files (with `--force`): called once the new render
    /// is ready to write its first frame, so a render that fails to start (no GPU
    /// adapter, no equilibrium to start from) leaves the earlier one whole.
    pub fn remove_stale(&mut self) -> Result<usize> {
        for path in std::mem::take(&mut self.stale) {
            if path.is_file() {
                std::fs::remove_file(&path)
                    .with_context(|| format!("cannot remove stale {}", path.display()))?;
                self.removed += 1;
            }
        }
        Ok(self.removed)
    }
}

impl Drop for ClaimedDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.lock);
    }
}

/// Files a render writes into its folder (and may remove again with `--force`).
fn is_ours(name: &str) -> bool {
    let frame = name
        .strip_prefix("frame_")
        .and_then(|r| r.strip_suffix(".png"))
        .is_some_and(|d| d.len() >= 5 && d.bytes().all(|b| b.is_ascii_digit()));
    let temp = name.starts_with('.') && name.contains(".tmp");
    frame || temp || matches!(name, "data.csv" | "landscape.csv")
}

/// Whether process `pid` is running (conservatively yes where this cannot be told).
fn alive(pid: u32) -> bool {
    if cfg!(target_os = "linux") {
        Path::new(&format!("/proc/{pid}")).exists()
    } else {
        true
    }
}

/// Takes `dir` for a render: created if missing, locked against a second render, and
/// empty unless `force` — in which case the frames, data.csv and landscape.csv of an
/// earlier render are removed by `ClaimedDir::remove_stale` once the new render starts
/// writing (other files are left alone), so `frame_%05d.png` never picks up a stale
/// frame.
pub fn claim_dir(dir: &Path, force: bool) -> Result<ClaimedDir> {
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create output folder {}", dir.display()))?;
    let lock = dir.join(LOCK_FILE);
    take_lock(&lock).with_context(|| format!("output folder {}", dir.display()))?;
    let mut claim = ClaimedDir {
        lock,
        stale: Vec::new(),
        removed: 0,
    };
    let entries: Vec<String> = std::fs::read_dir(dir)
        .with_context(|| format!("cannot read output folder {}", dir.display()))?
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n != LOCK_FILE)
        .collect();
    if !entries.is_empty() && !force {
        bail!(
            "output folder {} is not empty (use --force to replace an earlier render's frames)",
            dir.display()
        );
    }
    claim.stale = entries
        .iter()
        .filter(|n| is_ours(n))
        .map(|n| dir.join(n))
        .collect();
    Ok(claim)
}

/// Creates the lock file with this process's id; a lock left by a process that no
/// longer runs is taken over, a live one is refused.
fn take_lock(lock: &Path) -> Result<()> {
    // the lock appears with its content at once: written under a private name, then
    // hard-linked to the lock's name (which fails if a lock exists)
    let own = crate::output::temp_name(lock);
    std::fs::write(&own, format!("{}\n", std::process::id())).context("is not writable")?;
    let result = take_lock_from(lock, &own);
    let _ = std::fs::remove_file(&own);
    result
}

fn take_lock_from(lock: &Path, own: &Path) -> Result<()> {
    for _ in 0..2 {
        match link_or_create(own, lock) {
            Ok(()) => return Ok(()),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                let text = std::fs::read_to_string(lock).unwrap_or_default();
                match text.trim().parse::<u32>() {
                    Ok(pid) if alive(pid) => bail!(
                        "is in use by another render (process {pid}; lock file {}). \
                         Wait for it, or choose another --out",
                        lock.display()
                    ),
                    // stale or unreadable: taken over
                    _ => std::fs::remove_file(lock)
                        .with_context(|| format!("cannot remove stale {}", lock.display()))?,
                }
            }
            Err(e) => return Err(e).context("is not writable"),
        }
    }
    bail!("cannot take the lock {}", lock.display())
}

/// `path` with `.` and `..` resolved lexically (no file system access).
fn normalised(path: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in path.components() {
        match c {
            std::path::Component::CurDir => {}
            std::path::Component::ParentDir => {
                out.pop();
            }
            other => out.push(other),
        }
    }
    out
}

/// Makes `lock` a hard link of `own` (atomic: it appears with its content); where the
/// file system has no hard links, creates it exclusively and writes the content.
fn link_or_create(own: &Path, lock: &Path) -> std::io::Result<()> {
    match std::fs::hard_link(own, lock) {
        Err(e) if e.kind() != std::io::ErrorKind::AlreadyExists => {
            let content = std::fs::read(own)?;
            let mut f = std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(lock)?;
            f.write_all(&content)
        }
        other => other,
    }
}

/// Checks `--gif PATH` before any rendering: a file name whose folder exists, not a
/// folder, not inside the frame folder, and not an existing file unless `force`.
pub fn check_gif(gif: &Path, frames: &Path, force: bool) -> Result<()> {
    if gif.is_dir() {
        bail!("--gif {} is a folder; give a file name", gif.display());
    }
    let parent = gif
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    // inside the frame folder, lexically (the folder may not exist yet) or once both
    // resolve (through links)
    let lexical = std::path::absolute(parent)
        .ok()
        .zip(std::path::absolute(frames).ok())
        .is_some_and(|(p, f)| normalised(&p).starts_with(normalised(&f)));
    let resolved = parent
        .canonicalize()
        .ok()
        .zip(frames.canonicalize().ok())
        .is_some_and(|(p, f)| p.starts_with(f));
    if lexical || resolved {
        bail!(
            "--gif {} is inside the frame folder {}; write it elsewhere",
            gif.display(),
            frames.display()
        );
    }
    if !parent.is_dir() {
        bail!("folder of --gif {} does not exist", gif.display());
    }
    if gif.exists() && !force {
        bail!("--gif {} exists (use --force to replace it)", gif.display());
    }
    Ok(())
}

/// One frame for the writer: its image and its data.csv row.
struct Job {
    index: usize,
    image: RgbaImage,
    row: String,
}

/// What the writer did.
#[derive(Debug, Clone, Copy, Default)]
pub struct WriterStats {
    pub frames: usize,
    /// Most frames alive at once between the renderer and the disk (the bounded queue,
    /// plus the one being encoded and the one being pushed).
    pub peak_frames_held: usize,
}

/// The writer thread and the queue to it.
pub struct FrameWriter {
    tx: Option<crossbeam_channel::Sender<Job>>,
    handle: Option<std::thread::JoinHandle<Result<usize>>>,
    held: Arc<AtomicUsize>,
    peak: Arc<AtomicUsize>,
    /// The GIF's temporary file and destination, renamed by `finish` only.
    gif: Option<(PathBuf, PathBuf)>,
}

/// A GIF being streamed to a temporary file beside its destination.
struct GifStream {
    dest: PathBuf,
    tmp: PathBuf,
    fps: u32,
}

impl FrameWriter {
    /// Starts the writer: data.csv begins with `header`; the GIF (if any) is written to
    /// a temporary name and renamed when the writer finishes.
    pub fn start(dir: &Path, header: &str, gif: Option<(&Path, u32)>) -> Result<Self> {
        let csv_path = dir.join("data.csv");
        let mut csv = std::fs::File::create(&csv_path)
            .with_context(|| format!("cannot write {}", csv_path.display()))?;
        csv.write_all(header.as_bytes())?;
        let gif = gif.map(|(dest, fps)| GifStream {
            dest: dest.to_path_buf(),
            tmp: crate::output::temp_name(dest),
            fps,
        });
        let gif_paths = gif.as_ref().map(|g| (g.tmp.clone(), g.dest.clone()));
        let (tx, rx) = crossbeam_channel::bounded::<Job>(QUEUE_FRAMES);
        let held = Arc::new(AtomicUsize::new(0));
        let peak = Arc::new(AtomicUsize::new(0));
        let dir = dir.to_path_buf();
        let h = held.clone();
        let handle = std::thread::spawn(move || -> Result<usize> {
            let result = write_all(&dir, csv, gif.as_ref(), &rx, &h);
            // drain so a blocked push returns
            drop(rx);
            result
        });
        Ok(Self {
            tx: Some(tx),
            handle: Some(handle),
            held,
            peak,
            gif: gif_paths,
        })
    }

    /// Queues one frame (blocks while the queue is full). An error means the writer
    /// stopped; `finish` says why.
    pub fn push(&self, index: usize, image: RgbaImage, row: String) -> Result<()> {
        let now = self.held.fetch_add(1, Ordering::SeqCst) + 1;
        self.peak.fetch_max(now, Ordering::SeqCst);
        let job = Job { index, image, row };
        match &self.tx {
            Some(tx) if tx.send(job).is_ok() => Ok(()),
            _ => bail!("the frame writer stopped"),
        }
    }

    /// Waits for every queued frame to be written. The GIF replaces its destination
    /// only when `keep_gif` (the render succeeded or was stopped by the user) and it
    /// holds at least one frame; otherwise its temporary file is removed and an earlier
    /// GIF stays.
    pub fn finish(mut self, keep_gif: bool) -> Result<WriterStats> {
        drop(self.tx.take());
        let joined = match self.handle.take().map(|h| h.join()) {
            Some(Ok(r)) => r,
            Some(Err(_)) => Err(anyhow::anyhow!("the frame writer panicked")),
            None => Ok(0),
        };
        if let Some((tmp, dest)) = self.gif.take() {
            let keep = keep_gif && joined.as_ref().is_ok_and(|&n| n > 0);
            if keep {
                std::fs::rename(&tmp, &dest).with_context(|| {
                    let _ = std::fs::remove_file(&tmp);
                    format!("cannot move {} to {}", tmp.display(), dest.display())
                })?;
            } else {
                let _ = std::fs::remove_file(&tmp);
            }
        }
        Ok(WriterStats {
            frames: joined?,
            peak_frames_held: self.peak.load(Ordering::SeqCst),
        })
    }
}

impl Drop for FrameWriter {
    fn drop(&mut self) {
        drop(self.tx.take());
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
        if let Some((tmp, _)) = self.gif.take() {
            let _ = std::fs::remove_file(tmp);
        }
    }
}

/// The writer's loop: each frame to a PNG (renamed into place), then its data.csv row
/// (flushed), then into the GIF.
fn write_all(
    dir: &Path,
    mut csv: std::fs::File,
    gif: Option<&GifStream>,
    rx: &crossbeam_channel::Receiver<Job>,
    held: &AtomicUsize,
) -> Result<usize> {
    let mut gif_file = gif
        .map(|g| {
            std::fs::File::create(&g.tmp)
                .map(std::io::BufWriter::new)
                .with_context(|| format!("cannot write {}", g.tmp.display()))
        })
        .transpose()?;
    let result = (|| -> Result<usize> {
        let mut encoder = match (&mut gif_file, gif) {
            (Some(f), Some(g)) => {
                let mut e = image::codecs::gif::GifEncoder::new_with_speed(f, 10);
                e.set_repeat(image::codecs::gif::Repeat::Infinite)?;
                Some((e, image::Delay::from_numer_denom_ms(1000, g.fps.max(1))))
            }
            _ => None,
        };
        let mut count = 0;
        for job in rx.iter() {
            let png = super::frames::encode_png(&job.image)?;
            write_atomic(&dir.join(format!("frame_{:05}.png", job.index)), &png)?;
            csv.write_all(job.row.as_bytes())
                .and_then(|()| csv.flush())
                .context("cannot append to data.csv")?;
            if let Some((e, delay)) = &mut encoder {
                e.encode_frame(image::Frame::from_parts(job.image, 0, 0, *delay))
                    .context("encoding the GIF")?;
            }
            held.fetch_sub(1, Ordering::SeqCst);
            count += 1;
        }
        Ok(count)
    })();
    if let (Some(mut f), Some(g)) = (gif_file, gif) {
        // the encoder wrote its trailer when it was dropped above; `finish` renames
        let flushed = f.flush().is_ok() && f.get_ref().sync_all().is_ok();
        if result.is_ok() && !flushed {
            bail!("cannot write {}", g.tmp.display());
        }
    }
    csv.sync_all().context("cannot write data.csv")?;
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recognises_only_its_own_files() {
        for ours in [
            "frame_00000.png",
            "frame_123456.png",
            "data.csv",
            "landscape.csv",
            ".frame_00001.png.tmp42",
        ] {
            assert!(is_ours(ours), "{ours}");
        }
        for theirs in [
            "frame_1.png",
            "frame_0000a.png",
            "notes.txt",
            "out.gif",
            "data.csv.bak",
        ] {
            assert!(!is_ours(theirs), "{theirs}");
        }
    }
}
