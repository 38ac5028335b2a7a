//! What a role process recorded, handed to the orchestrator as a file of little-endian
//! `[i64; 4]` records (written once, at exit: nothing is written while measuring).

use std::io::Write;
use std::path::Path;

use anyhow::{Context, Result};

pub type Record = [i64; 4];

pub fn write(path: &Path, records: &[Record]) -> Result<()> {
    let mut out = Vec::with_capacity(records.len() * 32);
    for r in records {
        for v in r {
            out.extend_from_slice(&v.to_le_bytes());
        }
    }
    let mut f = std::fs::File::create(path).with_context(|| format!("{}", path.display()))?;
    f.write_all(&out)
        .with_context(|| format!("{}", path.display()))?;
    Ok(())
}

pub fn read(path: &Path) -> Result<Vec<Record>> {
    let b = std::fs::read(path).with_context(|| format!("{}", path.display()))?;
    Ok(b.chunks_exact(32)
        .map(|c| {
            let v = |i: usize| i64::from_le_bytes(c[i * 8..i * 8 + 8].try_into().unwrap_or([0; 8]));
            [v(0), v(1), v(2), v(3)]
        })
        .collect())
}
