//! Writing result files safely: to a temporary name beside the target, then renamed, so
//! a reader never sees a half-written file.

use anyhow::{Context, Result};

/// CSV of centreline profiles sampled at the same points: s, x, y, θ, κ, S, m_a (full
/// precision, round-trips through parsing).
pub fn profiles_csv(columns: [&[f64]; 7]) -> String {
    let mut out = String::from("s,x,y,theta,kappa,S,m_a\n");
    for i in 0..columns[0].len() {
        let row: Vec<String> = columns.iter().map(|c| format!("{:e}", c[i])).collect();
        out.push_str(&row.join(","));
        out.push('\n');
    }
    out
}
use std::path::Path;

/// The temporary name a file is written under before it is renamed to `path`: hidden,
/// in the same folder, tagged with the process id.
pub fn temp_name(path: &Path) -> std::path::PathBuf {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path.file_name().unwrap_or_default().to_string_lossy();
    dir.join(format!(".{name}.tmp{}", std::process::id()))
}

/// A number for a CSV or a message: the shortest text that parses back to the same
/// f64 (so a grid value −0.4 prints as -0.4), in scientific notation when it is huge
/// or tiny.
pub fn num(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || !x.is_finite() || (1e-4..1e15).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// Writes `bytes` to `path` atomically (temporary file in the same folder + rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    if path.file_name().is_none() {
        anyhow::bail!("output path {} has no file name", path.display());
    }
    let tmp = temp_name(path);
    // Written, flushed to disk (fsync), then renamed over the target, then the folder is
    // synced: a crash leaves either the old file or the whole new one.
    let write = || -> std::io::Result<()> {
        use std::io::Write;
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()
    };
    write().with_context(|| {
        let _ = std::fs::remove_file(&tmp);
        format!("cannot write {}", tmp.display())
    })?;
    std::fs::rename(&tmp, path).with_context(|| {
        let _ = std::fs::remove_file(&tmp);
        format!("cannot move {} to {}", tmp.display(), path.display())
    })?;
    if let Ok(d) = std::fs::File::open(dir) {
        let _ = d.sync_all();
    }
    Ok(())
}

/// One line on stderr; a closed stderr is ignored (the exit code still tells), where
/// `eprintln!` would panic.
pub fn emit_err(args: std::fmt::Arguments<'_>) {
    use std::io::Write;
    let mut err = std::io::stderr().lock();
    let _ = err.write_fmt(args).and_then(|()| err.write_all(b"\n"));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_and_replaces() {
        let dir = std::env::temp_dir().join(format!("elastica-out-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("a.csv");
        write_atomic(&f, b"one").unwrap();
        write_atomic(&f, b"two").unwrap();
        assert_eq!(std::fs::read(&f).unwrap(), b"two");
        let leftovers = std::fs::read_dir(&dir).unwrap().count();
        assert_eq!(leftovers, 1);
        assert!(write_atomic(&dir.join("missing/x.csv"), b"x").is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn numbers_round_trip_in_short_form() {
        assert_eq!(num(-0.4), "-0.4");
        assert_eq!(num(0.0), "0");
        assert_eq!(num(12.5), "12.5");
        assert_eq!(num(1e300), "1e300");
        assert_eq!(num(-2.5e-7), "-2.5e-7");
        for x in [0.1 + 0.2, std::f64::consts::PI * 1e20, -1.0 / 3.0, 5e-324] {
            assert_eq!(num(x).parse::<f64>().unwrap(), x);
        }
    }
}
