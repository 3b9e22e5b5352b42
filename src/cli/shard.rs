//! Sharded grids for a cluster's scheduler: `phase` or `morph-landscape` with
//! `--shard K/N --out OUT` computes every N-th grid line (from line K−1) and writes
//! `OUT.part-K-of-N`; `merge OUT` joins the N parts into exactly the files one unsharded
//! run writes.
//!
//! A part file is plain text: three header lines (which kind of grid and which part, the
//! grid's spec as JSON, the number of lines), then the rows of the lines this part
//! computed, then an end line (a part cut short lacks it). Numbers are written in Rust's
//! shortest round-trip form (NaN and inf included), so the merge reproduces every value
//! bit for bit. This module holds the shared file layer and the phase diagram's rows.

use crate::continuation::{EventKind, LineResult, PhaseSpec, Transition};
use anyhow::{Context, Result, bail};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Which share of the grid lines a run computes: part `k` (1-based) of `n`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub k: usize,
    pub n: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || format!("--shard must be K/N with 1 ≤ K ≤ N ≤ 100000 (e.g. 2/8), got {s:?}");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let (k, n): (usize, usize) = (
            k.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if k == 0 || k > n || n > 100_000 {
            return Err(bad());
        }
        Ok(Self { k, n })
    }
}

impl Shard {
    /// Line `index` (in grid order) belongs to this shard: lines are dealt out in turn,
    /// so every shard gets a similar mix of easy and hard lines.
    pub fn owns(&self, index: usize) -> bool {
        index % self.n == self.k - 1
    }

    /// `OUT.part-K-of-N`, beside OUT.
    pub fn path(&self, out: &Path) -> PathBuf {
        let name = out.file_name().unwrap_or_default().to_string_lossy();
        out.with_file_name(format!("{name}.part-{}-of-{}", self.k, self.n))
    }
}

const MAGIC: &str = "# elastica ";

/// The three header lines of a part of a `kind` grid ("phase", "morph-landscape").
pub fn header(kind: &str, spec: &str, shard: Shard, total: usize) -> String {
    format!(
        "{MAGIC}{kind} part {} of {}\n# spec {spec}\n# lines {total}\n",
        shard.k, shard.n
    )
}

/// The text of a phase part file for the lines this shard solved (index, result).
pub fn part_text(spec: &PhaseSpec, shard: Shard, lines: &[(usize, LineResult)]) -> Result<String> {
    let mut out = header(
        "phase",
        &serde_json::to_string(spec)?,
        shard,
        spec.line_count(),
    );
    for (i, l) in lines {
        let error = match &l.error {
            Some(e) => serde_json::to_string(e)?,
            None => "-".into(),
        };
        out += &format!(
            "L\t{i}\t{}\t{}\t{}\t{}\t{}\t{error}\n",
            l.fixed[0],
            l.fixed[1],
            l.points,
            l.failed,
            l.transitions.len()
        );
        for t in &l.transitions {
            out += &format!(
                "T\t{}\t{}\t{}\t{}\t{}\t{}\n",
                t.kind.name(),
                t.at,
                t.kappa0_before,
                t.tip_y_before,
                t.kappa0_after,
                t.tip_y_after
            );
        }
    }
    out += END;
    Ok(out)
}

/// The last line of a complete part file (a part cut short lacks it).
pub const END: &str = "# end\n";

/// One part file read back: its header and its rows (with their line numbers in the
/// file, for error messages).
pub struct Part {
    pub file: PathBuf,
    pub kind: String,
    k: usize,
    n: usize,
    pub spec: String,
    pub total: usize,
    pub rows: Vec<(usize, String)>,
}

impl Part {
    /// "FILE:ROW" for messages.
    pub fn at(&self, row: usize) -> String {
        format!("{}:{}", self.file.display(), row + 1)
    }

    /// A number in row `row` (shortest round-trip form, NaN and inf included).
    pub fn num(&self, row: usize, s: &str) -> Result<f64> {
        s.parse()
            .with_context(|| format!("{}: bad number {s:?}", self.at(row)))
    }

    /// A count or index in row `row`.
    pub fn count(&self, row: usize, s: &str) -> Result<usize> {
        s.parse()
            .with_context(|| format!("{}: bad count {s:?}", self.at(row)))
    }
}

fn read_part(file: &Path) -> Result<Part> {
    let text =
        std::fs::read_to_string(file).with_context(|| format!("cannot read {}", file.display()))?;
    let name = file.display();
    let Some(text) = text.strip_suffix(END) else {
        bail!("{name} is cut short (no end line): write it again with --shard");
    };
    let mut rows = text.lines().enumerate();
    let mut header = |what: &str| -> Result<String> {
        match rows.next() {
            Some((_, l)) if l.starts_with(what) => Ok(l[what.len()..].trim().to_string()),
            _ => bail!("{name} is not an elastica part file (no {what:?} line)"),
        }
    };
    let which = header(MAGIC)?;
    let spec = header("# spec")?;
    let total: usize = header("# lines")?
        .parse()
        .with_context(|| format!("{name}: bad line count"))?;
    let (kind, k, n) = which
        .split_once(" part ")
        .and_then(|(kind, rest)| {
            let (k, n) = rest.split_once(" of ")?;
            Some((kind.to_string(), k.parse().ok()?, n.parse().ok()?))
        })
        .with_context(|| format!("{name}: bad part header {which:?}"))?;
    Ok(Part {
        file: file.to_path_buf(),
        kind,
        k,
        n,
        spec,
        total,
        rows: rows.map(|(i, l)| (i, l.to_string())).collect(),
    })
}

/// The lines of a phase part.
fn phase_lines(part: &Part) -> Result<Vec<(usize, LineResult)>> {
    let mut lines: Vec<(usize, LineResult)> = Vec::new();
    let mut pending = 0usize;
    for (row, l) in &part.rows {
        let at = || part.at(*row);
        let num = |s: &str| part.num(*row, s);
        let count = |s: &str| part.count(*row, s);
        let f: Vec<&str> = l.split('\t').collect();
        match f.as_slice() {
            ["L", i, f0, f1, points, failed, transitions, error] if pending == 0 => {
                let error = match *error {
                    "-" => None,
                    e => Some(
                        serde_json::from_str::<String>(e)
                            .with_context(|| format!("{}: bad error text", at()))?,
                    ),
                };
                pending = count(transitions)?;
                lines.push((
                    count(i)?,
                    LineResult {
                        fixed: [num(f0)?, num(f1)?],
                        points: count(points)?,
                        failed: count(failed)?,
                        transitions: Vec::with_capacity(pending),
                        error,
                    },
                ));
            }
            ["T", kind, at_v, k0b, tyb, k0a, tya] if pending > 0 => {
                let kind = EventKind::from_name(kind)
                    .with_context(|| format!("{}: unknown event {kind:?}", at()))?;
                let t = Transition {
                    kind,
                    at: num(at_v)?,
                    kappa0_before: num(k0b)?,
                    tip_y_before: num(tyb)?,
                    kappa0_after: num(k0a)?,
                    tip_y_after: num(tya)?,
                };
                lines
                    .last_mut()
                    .expect("an L row came first")
                    .1
                    .transitions
                    .push(t);
                pending -= 1;
            }
            _ => bail!(
                "{}: unexpected row {l:?} (the file is damaged or cut short)",
                at()
            ),
        }
    }
    if pending > 0 {
        bail!(
            "{} is cut short: {pending} transitions missing at its end",
            part.file.display()
        );
    }
    Ok(lines)
}

/// The spec and lines (in grid order) of a merged phase diagram.
pub fn merge_phase(out: &Path, parts: &[Part]) -> Result<(PhaseSpec, Vec<LineResult>)> {
    let first = &parts[0];
    let spec: PhaseSpec = serde_json::from_str(&first.spec)
        .with_context(|| format!("{}: unreadable spec", first.file.display()))?;
    let lines = parts
        .iter()
        .map(|p| phase_lines(p).map(|l| (p.file.clone(), l)))
        .collect::<Result<Vec<_>>>()?;
    // every line where the grid puts it (its fixed values round-trip exactly)
    let fixed = spec.fixed_values();
    if fixed.len() != first.total {
        bail!(
            "{}: the line count does not fit the spec",
            first.file.display()
        );
    }
    for (file, list) in &lines {
        for (i, l) in list {
            if fixed.get(*i).is_some_and(|f| *f != l.fixed) {
                bail!(
                    "{}: line {i} is not at {:?} of the grid (the file is damaged)",
                    file.display(),
                    fixed[*i]
                );
            }
        }
    }
    Ok((spec, assemble(out, first.total, lines)?))
}

/// Every line of the grid exactly once, in order, from the parts' (index, value) lists.
pub fn assemble<T>(
    out: &Path,
    total: usize,
    parts: Vec<(PathBuf, Vec<(usize, T)>)>,
) -> Result<Vec<T>> {
    let n = parts.len();
    let files: Vec<PathBuf> = parts.iter().map(|p| p.0.clone()).collect();
    let mut lines: Vec<Option<(T, usize)>> = (0..total).map(|_| None).collect();
    for (which, (file, list)) in parts.into_iter().enumerate() {
        for (i, value) in list {
            let Some(slot) = lines.get_mut(i) else {
                bail!("{}: line {i} is beyond the grid's {total}", file.display());
            };
            if let Some((_, other)) = slot {
                bail!(
                    "line {i} is in both {} and {}: a duplicated part",
                    files[*other].display(),
                    file.display()
                );
            }
            *slot = Some((value, which));
        }
    }
    if let Some(i) = lines.iter().position(Option::is_none) {
        bail!(
            "line {i} is in no part (it belongs to {}, which is incomplete)",
            Shard { k: i % n + 1, n }.path(out).display()
        );
    }
    Ok(lines.into_iter().map(|l| l.expect("checked").0).collect())
}

/// Finds OUT.part-K-of-N beside OUT and checks that they are exactly parts 1…N of one
/// run (same kind, spec and size); returns them in order.
pub fn find_parts(out: &Path) -> Result<Vec<Part>> {
    let dir = out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = out
        .file_name()
        .with_context(|| format!("{} has no file name", out.display()))?
        .to_string_lossy()
        .into_owned();
    let prefix = format!("{name}.part-");
    let mut named: BTreeMap<usize, (usize, PathBuf)> = BTreeMap::new();
    let mut counts: BTreeMap<usize, Vec<PathBuf>> = BTreeMap::new();
    for entry in std::fs::read_dir(dir).with_context(|| format!("cannot read {}", dir.display()))? {
        let file_name = entry?.file_name().to_string_lossy().into_owned();
        let Some(rest) = file_name.strip_prefix(&prefix) else {
            continue;
        };
        let Some((k, n)) = rest
            .split_once("-of-")
            .and_then(|(k, n)| Some((k.parse::<usize>().ok()?, n.parse::<usize>().ok()?)))
        else {
            continue;
        };
        let path = dir.join(&file_name);
        if k == 0 || k > n {
            bail!("{}: there is no part {k} of {n}", path.display());
        }
        counts.entry(n).or_default().push(path.clone());
        if let Some((m, other)) = named.insert(k, (n, path.clone()))
            && m == n
        {
            bail!(
                "{} and {} both claim part {k} of {n}",
                other.display(),
                path.display()
            );
        }
    }
    if counts.is_empty() {
        bail!(
            "no part files {}.part-K-of-N found in {} (write them with phase or morph-landscape --shard K/N --out {})",
            name,
            dir.display(),
            out.display()
        );
    }
    if counts.len() > 1 {
        let list: Vec<String> = counts
            .iter()
            .map(|(n, files)| format!("{} file(s) of {n} parts", files.len()))
            .collect();
        bail!(
            "the parts of {} come from runs with different shard counts ({}); remove the stale ones",
            out.display(),
            list.join(", ")
        );
    }
    let n = *counts.keys().next().expect("one count");
    let shard_path = |k: usize| Shard { k, n }.path(out);
    let missing: Vec<String> = (1..=n)
        .filter(|k| !named.contains_key(k))
        .map(|k| shard_path(k).display().to_string())
        .collect();
    if !missing.is_empty() {
        bail!("missing part(s): {}", missing.join(", "));
    }
    let parts: Vec<Part> = (1..=n)
        .map(|k| read_part(&named[&k].1))
        .collect::<Result<_>>()?;
    let first = &parts[0];
    for (k, p) in (1..=n).zip(&parts) {
        if (p.k, p.n) != (k, n) {
            bail!(
                "{} holds part {} of {}, not part {k} of {n}: a duplicated or renamed part",
                p.file.display(),
                p.k,
                p.n
            );
        }
        if p.kind != first.kind || p.spec != first.spec || p.total != first.total {
            bail!(
                "{} comes from a different grid than {} (their specs differ)",
                p.file.display(),
                first.file.display()
            );
        }
    }
    Ok(parts)
}
