//! `cargo xtask fixtures [--check]`.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::{Arc, Mutex};

use anyhow::{Context, Result, bail};
use mpc::{FileStore, TerminalKey, TerminalSet, TerminalStore};
use polytope::Tol;
use sim::Scenario;
use sim::fixtures::{closed_loop_fixture, fixtures_dir, offline_fixture};
use sim::offline::shipped_sets_dir;
use sim::scenario::BUILTIN_NAMES;

const STALE: &str = "fixtures are stale: run `cargo xtask fixtures` and commit the result";

/// A store that never loads from disk and records every set computed.
#[derive(Default)]
struct Recording {
    sets: Mutex<BTreeMap<TerminalKey, TerminalSet>>,
}

impl TerminalStore for Recording {
    fn load(&self, key: &TerminalKey) -> Option<TerminalSet> {
        self.sets.lock().ok()?.get(key).cloned()
    }
    fn store(&self, key: &TerminalKey, set: &TerminalSet) {
        if let Ok(mut m) = self.sets.lock() {
            m.insert(key.clone(), set.clone());
        }
    }
}

fn pretty(v: &impl serde::Serialize) -> Result<String> {
    let mut s = serde_json::to_string_pretty(v)?;
    s.push('\n');
    Ok(s)
}

fn check_json(path: &Path, fresh: &str, rel: f64) -> Result<()> {
    let old = std::fs::read_to_string(path)
        .with_context(|| format!("{}: missing. {STALE}", path.display()))?;
    let a: serde_json::Value = serde_json::from_str(&old)
        .with_context(|| format!("{}: not JSON. {STALE}", path.display()))?;
    let b: serde_json::Value = serde_json::from_str(fresh)?;
    if let Some(m) = sim::fixtures::json_mismatch(&a, &b, rel, 1e-12) {
        bail!("{}: {m}. {STALE}", path.display());
    }
    Ok(())
}

pub fn run(check: bool) -> Result<()> {
    let store = Arc::new(Recording::default());
    let dir = fixtures_dir();
    for name in BUILTIN_NAMES {
        let s = Scenario::builtin(name)?;
        eprintln!("{name}: offline data");
        let off =
            offline_fixture(&s, Some(&*store)).with_context(|| format!("{name}: offline data"))?;
        eprintln!("{name}: closed loop");
        let cl = closed_loop_fixture(&s, Some(store.clone() as Arc<dyn TerminalStore>))
            .with_context(|| format!("{name}: closed loop"))?;
        let (off_s, cl_s) = (pretty(&off)?, pretty(&cl)?);
        let sub = dir.join(name);
        if check {
            check_json(&sub.join("offline.json"), &off_s, 1e-9)?;
            check_json(&sub.join("closed-loop.json"), &cl_s, 1e-6)?;
        } else {
            std::fs::create_dir_all(&sub).with_context(|| sub.display().to_string())?;
            std::fs::write(sub.join("offline.json"), off_s)?;
            std::fs::write(sub.join("closed-loop.json"), cl_s)?;
        }
    }
    let sets = store.sets.lock().map_err(|_| anyhow::anyhow!("poisoned lock"))?.clone();
    let shipped = shipped_sets_dir();
    let files = FileStore::new(&shipped);
    let existing: Vec<String> = match std::fs::read_dir(&shipped) {
        Ok(rd) => rd
            .filter_map(|e| e.ok())
            .filter_map(|e| {
                e.file_name().to_str().and_then(|n| n.strip_suffix(".cset")).map(str::to_owned)
            })
            .collect(),
        Err(_) => Vec::new(),
    };
    if check {
        for (key, set) in &sets {
            let Some(old) = files.load(key) else {
                bail!("{}: no shipped terminal set for key {}. {STALE}", shipped.display(), key.0);
            };
            let tol = Tol::DEFAULT.scaled(10.0);
            if !(old.set.approx_eq(&set.set, tol)?) || old.method != set.method {
                bail!(
                    "{}/{}.cset differs from the recomputed set. {STALE}",
                    shipped.display(),
                    key.0
                );
            }
        }
        if let Some(extra) = existing.iter().find(|k| !sets.keys().any(|s| &s.0 == *k)) {
            bail!("{}/{extra}.cset is no longer used. {STALE}", shipped.display());
        }
        eprintln!("fixtures are up to date ({} terminal sets)", sets.len());
    } else {
        for k in &existing {
            std::fs::remove_file(shipped.join(format!("{k}.cset")))?;
        }
        for (key, set) in &sets {
            // Wall times are not data: ship the sets with a zero elapsed time
            // so that regenerating them changes no file.
            let mut s = set.clone();
            s.elapsed = std::time::Duration::ZERO;
            files.store(key, &s);
        }
        eprintln!(
            "wrote {} and {} terminal sets in {}",
            dir.display(),
            sets.len(),
            shipped.display()
        );
    }
    Ok(())
}
