//! Our bearing estimator on `doa_bench.py dump`'s dataset, converted by
//! `scripts/npz_to_raw.py`: prints `trial,az_deg,ms` for `doa_bench.py score`. The time is
//! the estimator's own per window (alignment, snapshot, delay-and-sum), on one core.
//! Run through `crates/acoustic/scripts/compare_doa.sh`.

use anyhow::{Context, Result, bail};
use robotx_acoustic::{Beamformer, ping_in_window};
use std::time::Instant;

fn main() -> Result<()> {
    let prefix = std::env::args().nth(1).context("usage: doa_peer PREFIX (PREFIX.txt, PREFIX.f32)")?;
    let text = std::fs::read_to_string(format!("{prefix}.txt")).with_context(|| format!("reading {prefix}.txt"))?;
    let mut lines = text.lines();
    let head: Vec<f64> =
        lines.next().context("empty header")?.split_whitespace().map(str::parse).collect::<Result<_, _>>()?;
    let [t, m, n, fs, c] = head[..] else { bail!("header: trials channels samples fs c") };
    let (t, m, n) = (t as usize, m as usize, n as usize);
    let xs: Vec<f64> =
        lines.next().context("no mic x")?.split_whitespace().map(str::parse).collect::<Result<_, _>>()?;
    let ys: Vec<f64> =
        lines.next().context("no mic y")?.split_whitespace().map(str::parse).collect::<Result<_, _>>()?;
    let f0: Vec<f64> = lines.map(str::parse).collect::<Result<_, _>>()?;
    if xs.len() != m || ys.len() != m || f0.len() != t {
        bail!("header: {m} channels, {} x, {} y, {t} trials, {} frequencies", xs.len(), ys.len(), f0.len());
    }
    let raw = std::fs::read(format!("{prefix}.f32")).with_context(|| format!("reading {prefix}.f32"))?;
    if raw.len() != 4 * t * m * n {
        bail!("{prefix}.f32: {} bytes, want {}", raw.len(), 4 * t * m * n);
    }
    let data: Vec<f64> = raw.chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64).collect();
    let elements: Vec<[f64; 3]> = xs.iter().zip(&ys).map(|(&x, &y)| [x, y, 0.0]).collect();
    let beam = Beamformer::new(&elements, c).map_err(anyhow::Error::msg)?;
    println!("trial,az_deg,ms");
    for (i, f) in f0.iter().enumerate() {
        let w = &data[i * m * n..(i + 1) * m * n];
        let chans: Vec<&[f64]> = w.chunks_exact(n).collect();
        let t0 = Instant::now();
        let d = ping_in_window(&chans, fs, *f, 4e-3).and_then(|p| beam.direction(&p));
        let ms = t0.elapsed().as_secs_f64() * 1e3;
        let az = d.map_or(f64::NAN, |d| d.azimuth.to_degrees().rem_euclid(360.0));
        println!("{i},{az:.4},{ms:.4}");
    }
    Ok(())
}
