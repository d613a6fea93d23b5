//! Checkpoint files: everything a run needs to go on bit for bit (the core's
//! [`Snapshot`], the series the program has accumulated, the run's settings), in a versioned,
//! checksummed binary format, written atomically, the last two kept in `<out>/checkpoints/`.
//!
//! A file is (integers little-endian):
//!
//! | bytes | what |
//! |---|---|
//! | 16 | magic `MICROCOLONY-CKPT` |
//! | 4 | format version ([`FORMAT`]) |
//! | 2 + n | the program version that wrote it (length, UTF-8) |
//! | 8 | the schema: a hash of the configuration's key names ([`schema`]) |
//! | 8 | length of the payload before compression |
//! | 8 | length of the compressed payload |
//! | 4 | CRC-32 of every byte before it and of the compressed payload |
//! | … | the payload: zstd of postcard of [`Checkpoint`] |
//!
//! postcard's encoding is stable (its 1.0 wire format) and keeps every f64 bit; zstd makes the
//! file about a third. A file of another program version is refused, not read: another
//! version may follow another trajectory from the same state (decision 0008), and a resumed
//! run is promised to be the run that was interrupted.

use crate::output;
use anyhow::{Context, Result};
use microcolony::measure::{Sample, SphereRow};
use microcolony::Snapshot;
use serde::{Deserialize, Serialize};
use std::io::Read;
use std::path::{Path, PathBuf};

pub const MAGIC: &[u8; 16] = b"MICROCOLONY-CKPT";
/// The layout of the file and of [`Checkpoint`]; raised with any change to either.
pub const FORMAT: u32 = 5;
/// The folder of the checkpoints inside the output folder.
pub use crate::output::CHECKPOINT_FOLDER as FOLDER;
/// How many checkpoints are kept (the newest and the one before, in case the newest is bad).
pub const KEEP: usize = 2;

/// What the program accumulated besides the simulation, and how the run was asked for.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Checkpoint {
    pub snapshot: Snapshot,
    pub samples: Vec<Sample>,
    pub invasion_snapshot: Option<Vec<SphereRow>>,
    pub frames: Vec<Frame>,
    pub settings: Settings,
    /// Simulated minute of the next periodic checkpoint, if any.
    pub next_checkpoint_min: Option<f64>,
    /// Wall-clock seconds the run had taken before this checkpoint (summed over resumes).
    pub wall_s: f64,
    /// The ParaView and render frames recorded so far (written at the end of the run).
    pub viz: microcolony_viz::Recorder,
}

/// A bright-field frame rendered so far (`GrayFrame`'s fields).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Frame {
    pub time_min: f64,
    pub width: u32,
    pub height: u32,
    pub bit_depth: u8,
    pub data: Vec<u16>,
}

/// What [`Checkpoint`] is, borrowed from the running program (the same encoding: postcard
/// writes a slice as a Vec and a reference as its value), so that writing one copies nothing.
#[derive(Serialize)]
pub struct CheckpointRef<'a> {
    pub snapshot: &'a Snapshot,
    pub samples: &'a [Sample],
    pub invasion_snapshot: Option<&'a [SphereRow]>,
    pub frames: &'a [FrameRef<'a>],
    pub settings: &'a Settings,
    pub next_checkpoint_min: Option<f64>,
    pub wall_s: f64,
    pub viz: &'a microcolony_viz::Recorder,
}

/// [`Frame`], borrowed.
#[derive(Serialize)]
pub struct FrameRef<'a> {
    pub time_min: f64,
    pub width: u32,
    pub height: u32,
    pub bit_depth: u8,
    pub data: &'a [u16],
}

/// The run's options that are not configuration keys (`microcolony run`'s flags).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq, Default)]
pub struct Settings {
    pub brightfield_every: Option<u64>,
    pub brightfield_pixel: f64,
    pub brightfield_size: u32,
    pub brightfield_blur: f64,
    pub brightfield_noise: f64,
    pub checkpoint_every_min: Option<f64>,
    pub checkpoint_wall_min: Option<f64>,
    pub serial_below: Option<usize>,
    pub vtk_every: Option<f64>,
    pub vtk_base64: bool,
    pub frames_every: Option<f64>,
}

/// Why a checkpoint file cannot be used: a sentence that names the file.
#[derive(Debug)]
pub struct Unusable(pub String);

impl std::fmt::Display for Unusable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Unusable {}

/// A hash of the configuration's key names in their order: a program whose keys differ lays
/// the configuration out differently (FNV-1a; stable, unlike std's hasher).
pub fn schema() -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for k in microcolony::config::DOCS {
        for b in k.0.bytes().chain([0]) {
            h ^= b as u64;
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    }
    h
}

fn version() -> &'static str {
    env!("CARGO_PKG_VERSION")
}

/// The file's bytes for a checkpoint.
pub fn encode(c: &CheckpointRef) -> Result<Vec<u8>> {
    let raw = postcard::to_stdvec(c).context("could not encode the checkpoint")?;
    let packed = zstd::bulk::compress(&raw, 3).context("could not compress the checkpoint")?;
    let v = version().as_bytes();
    let mut out = Vec::with_capacity(packed.len() + 64);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&FORMAT.to_le_bytes());
    out.extend_from_slice(&(v.len() as u16).to_le_bytes());
    out.extend_from_slice(v);
    out.extend_from_slice(&schema().to_le_bytes());
    out.extend_from_slice(&(raw.len() as u64).to_le_bytes());
    out.extend_from_slice(&(packed.len() as u64).to_le_bytes());
    let mut crc = crc32fast::Hasher::new();
    crc.update(&out);
    crc.update(&packed);
    out.extend_from_slice(&crc.finalize().to_le_bytes());
    out.extend_from_slice(&packed);
    Ok(out)
}

/// Reads a little-endian field, or says the file ends inside the header.
struct Fields<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Fields<'a> {
    fn take(&mut self, n: usize) -> std::result::Result<&'a [u8], String> {
        let end = self.at.checked_add(n).filter(|&e| e <= self.bytes.len());
        let end = end.ok_or_else(|| {
            format!(
                "it is truncated: {} bytes end inside the header",
                self.bytes.len()
            )
        })?;
        let s = &self.bytes[self.at..end];
        self.at = end;
        Ok(s)
    }

    fn u64(&mut self) -> std::result::Result<u64, String> {
        Ok(u64::from_le_bytes(
            self.take(8)?.try_into().expect("8 bytes"),
        ))
    }
}

/// The checkpoint in a file's bytes, or why not (a clause: "it is truncated: …").
pub fn decode(bytes: &[u8]) -> std::result::Result<Checkpoint, String> {
    let mut f = Fields { bytes, at: 0 };
    if f.take(MAGIC.len())? != MAGIC {
        return Err(
            "it is not a microcolony checkpoint (its first bytes are not MICROCOLONY-CKPT)".into(),
        );
    }
    let format = u32::from_le_bytes(f.take(4)?.try_into().expect("4 bytes"));
    if format != FORMAT {
        return Err(format!(
            "it is in checkpoint format {format}; this program reads format {FORMAT}"
        ));
    }
    let vlen = u16::from_le_bytes(f.take(2)?.try_into().expect("2 bytes")) as usize;
    let written_by = String::from_utf8_lossy(f.take(vlen)?).to_string();
    let schema_of_file = f.u64()?;
    let raw_len = f.u64()?;
    let packed_len = f.u64()?;
    let header_end = f.at;
    let crc_stored = u32::from_le_bytes(f.take(4)?.try_into().expect("4 bytes"));
    let payload = &bytes[f.at..];
    if (payload.len() as u64) < packed_len {
        return Err(format!(
            "it is truncated: {} of its {} bytes",
            bytes.len(),
            f.at as u64 + packed_len
        ));
    }
    if payload.len() as u64 > packed_len {
        return Err(format!(
            "it has {} bytes after its end",
            payload.len() as u64 - packed_len
        ));
    }
    let mut crc = crc32fast::Hasher::new();
    crc.update(&bytes[..header_end]);
    crc.update(payload);
    let crc_found = crc.finalize();
    if crc_found != crc_stored {
        return Err(format!(
            "it is corrupted: its checksum is {crc_found:08x}, the header says {crc_stored:08x}"
        ));
    }
    if written_by != version() {
        return Err(format!(
            "it was written by microcolony {written_by}, this is {}: another version may follow another trajectory, so it would not continue the same run",
            version()
        ));
    }
    if schema_of_file != schema() {
        return Err(
            "it was written by a program with other configuration keys (same version number, another build)".into(),
        );
    }
    // Decompressed up to the stated length only, growing as the data really decompresses (a
    // forged length cannot make it allocate more than the data gives).
    let mut raw = Vec::new();
    zstd::stream::read::Decoder::new(payload)
        .and_then(|d| d.take(raw_len.saturating_add(1)).read_to_end(&mut raw))
        .map_err(|e| format!("its payload does not decompress: {e}"))?;
    if raw.len() as u64 != raw_len {
        return Err(format!(
            "its payload decompresses to {} bytes, the header says {raw_len}",
            raw.len()
        ));
    }
    let (c, rest): (Checkpoint, _) =
        postcard::take_from_bytes(&raw).map_err(|e| format!("its payload does not decode: {e}"))?;
    if !rest.is_empty() {
        return Err("its payload has bytes after the checkpoint".into());
    }
    c.snapshot
        .check()
        .map_err(|e| format!("its state is inconsistent: {e}"))?;
    Ok(c)
}

/// `<dir>/checkpoints/step-<step>.ckpt`.
pub fn path_for(dir: &Path, step: u64) -> PathBuf {
    dir.join(FOLDER).join(format!("step-{step:015}.ckpt"))
}

/// The checkpoint files of `dir`, newest (largest step) first.
pub fn list(dir: &Path) -> Vec<PathBuf> {
    let mut found: Vec<(u64, PathBuf)> = std::fs::read_dir(dir.join(FOLDER))
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| {
            let name = e.file_name().to_string_lossy().to_string();
            let step = name.strip_prefix("step-")?.strip_suffix(".ckpt")?;
            Some((step.parse().ok()?, e.path()))
        })
        .collect();
    found.sort_by_key(|f| std::cmp::Reverse(f.0));
    found.into_iter().map(|f| f.1).collect()
}

/// Writes a checkpoint atomically and removes all but the [`KEEP`] newest. Returns its path.
pub fn write(dir: &Path, c: &CheckpointRef) -> Result<PathBuf> {
    let path = path_for(dir, c.snapshot.step_count);
    std::fs::create_dir_all(dir.join(FOLDER))
        .with_context(|| format!("could not create {}", dir.join(FOLDER).display()))?;
    let bytes = encode(c)?;
    output::write_atomically(&path, &bytes)?;
    for old in list(dir).into_iter().skip(KEEP) {
        std::fs::remove_file(&old)
            .with_context(|| format!("could not remove the old checkpoint {}", old.display()))?;
    }
    Ok(path)
}

/// Reads one checkpoint file; the error names it and says what is wrong.
pub fn read(path: &Path) -> std::result::Result<Checkpoint, Unusable> {
    let bytes = std::fs::read(path).map_err(|e| {
        Unusable(format!(
            "the checkpoint {} cannot be read: {e}",
            path.display()
        ))
    })?;
    decode(&bytes).map_err(|why| {
        Unusable(format!(
            "the checkpoint {} is unusable: {why}",
            path.display()
        ))
    })
}

/// The newest checkpoint of `dir` that reads and that `use_it` accepts (it restores the
/// simulation), telling `warn` about every newer one that does not, which names the file and
/// why (then the previous one is tried). An error when none is usable.
pub fn newest<T>(
    dir: &Path,
    mut use_it: impl FnMut(Checkpoint) -> std::result::Result<T, String>,
    mut warn: impl FnMut(&str),
) -> Result<(PathBuf, T)> {
    let files = list(dir);
    if files.is_empty() && dir.join("summary.json").exists() {
        anyhow::bail!(crate::exit::IoFailure(format!(
            "{} holds a finished run (summary.json) and no checkpoint; there is nothing to resume",
            dir.display()
        )));
    }
    if files.is_empty() {
        anyhow::bail!(crate::exit::IoFailure(format!(
            "{} holds no checkpoint ({}/step-*.ckpt); there is nothing to resume",
            dir.display(),
            dir.join(FOLDER).display()
        )));
    }
    let mut reasons = Vec::new();
    for (k, path) in files.iter().enumerate() {
        let got = read(path).and_then(|c| {
            use_it(c).map_err(|why| {
                Unusable(format!(
                    "the checkpoint {} is unusable: {why}",
                    path.display()
                ))
            })
        });
        match got {
            Ok(t) => return Ok((path.clone(), t)),
            Err(e) => {
                let next = if k + 1 < files.len() {
                    "; using the previous one"
                } else {
                    ""
                };
                warn(&format!("{e}{next}"));
                reasons.push(e.0);
            }
        }
    }
    anyhow::bail!(crate::exit::IoFailure(format!(
        "no checkpoint in {} is usable: {}",
        dir.join(FOLDER).display(),
        reasons.join("; ")
    )))
}

#[cfg(test)]
mod tests {
    use super::*;
    use microcolony::{Config, Simulation};
    use proptest::prelude::*;

    fn sample_checkpoint() -> Checkpoint {
        let mut c = Config::default();
        c.run.max_cells = 4;
        let mut sim = Simulation::new(c).unwrap();
        for _ in 0..30 {
            sim.step();
        }
        sim.compute_forces();
        Checkpoint {
            samples: vec![microcolony::measure::sample(&sim)],
            invasion_snapshot: Some(microcolony::measure::snapshot(&sim)),
            snapshot: sim.snapshot(),
            frames: vec![Frame {
                time_min: 1.0,
                width: 2,
                height: 1,
                bit_depth: 8,
                data: vec![3, 250],
            }],
            settings: Settings::default(),
            next_checkpoint_min: Some(2.0),
            wall_s: 0.5,
            viz: {
                let mut r = microcolony_viz::Recorder::new(Some(1.0), Some(1.0));
                r.on_sample(&sim);
                r
            },
        }
    }

    fn bytes_of(c: &Checkpoint) -> Vec<u8> {
        postcard::to_stdvec(c).unwrap()
    }

    /// The file of an owned checkpoint, through its borrowed form (as the program writes it).
    fn file_of(c: &Checkpoint) -> Vec<u8> {
        let frames: Vec<FrameRef> = c
            .frames
            .iter()
            .map(|f| FrameRef {
                time_min: f.time_min,
                width: f.width,
                height: f.height,
                bit_depth: f.bit_depth,
                data: &f.data,
            })
            .collect();
        encode(&CheckpointRef {
            snapshot: &c.snapshot,
            samples: &c.samples,
            invasion_snapshot: c.invasion_snapshot.as_deref(),
            frames: &frames,
            settings: &c.settings,
            next_checkpoint_min: c.next_checkpoint_min,
            wall_s: c.wall_s,
            viz: &c.viz,
        })
        .unwrap()
    }

    #[test]
    fn a_checkpoint_reads_back_bit_for_bit() {
        let c = sample_checkpoint();
        let back = decode(&file_of(&c)).unwrap();
        assert_eq!(bytes_of(&back), bytes_of(&c));
    }

    #[test]
    fn truncated_corrupted_and_foreign_files_are_named_as_such() {
        let good = file_of(&sample_checkpoint());
        let cut = &good[..good.len() - 10];
        assert!(decode(cut).unwrap_err().contains("truncated"));
        assert!(decode(&good[..20]).unwrap_err().contains("truncated"));
        let mut bad = good.clone();
        let k = bad.len() - 100;
        bad[k] ^= 0x40;
        assert!(decode(&bad).unwrap_err().contains("corrupted"));
        let mut other = good.clone();
        other[16] = 9;
        assert!(decode(&other).unwrap_err().contains("format 9"));
        assert!(decode(b"hello").unwrap_err().contains("truncated"));
        assert!(decode(&[b'x'; 64])
            .unwrap_err()
            .contains("not a microcolony"));
    }

    /// A file written by another program version: the header's version differs (and its
    /// checksum is right), so it is refused by name.
    #[test]
    fn another_program_version_is_refused() {
        let good = file_of(&sample_checkpoint());
        let forged = reseal(&good, |h| {
            let at = 16 + 4 + 2;
            h[at] = b'9';
        });
        let e = decode(&forged).unwrap_err();
        assert!(e.contains("written by microcolony 9"), "{e}");
        // The forging of the property test below reaches the whole reader: an untouched
        // payload under a forged header reads.
        let raw = bytes_of(&sample_checkpoint());
        assert!(decode(&forge(&raw)).is_ok());
    }

    /// The file with its header changed by `edit` and the checksum made right again.
    fn reseal(file: &[u8], edit: impl Fn(&mut Vec<u8>)) -> Vec<u8> {
        let vlen = u16::from_le_bytes([file[20], file[21]]) as usize;
        let header_end = 22 + vlen + 24;
        let mut h = file[..header_end].to_vec();
        let payload = &file[header_end + 4..];
        edit(&mut h);
        let mut crc = crc32fast::Hasher::new();
        crc.update(&h);
        crc.update(payload);
        h.extend_from_slice(&crc.finalize().to_le_bytes());
        h.extend_from_slice(payload);
        h
    }

    /// A file whose payload is replaced (zstd of `raw`) with a valid header and checksum.
    fn forge(raw: &[u8]) -> Vec<u8> {
        let packed = zstd::bulk::compress(raw, 1).unwrap();
        let v = version().as_bytes();
        let mut out = Vec::new();
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&FORMAT.to_le_bytes());
        out.extend_from_slice(&(v.len() as u16).to_le_bytes());
        out.extend_from_slice(v);
        out.extend_from_slice(&schema().to_le_bytes());
        out.extend_from_slice(&(raw.len() as u64).to_le_bytes());
        out.extend_from_slice(&(packed.len() as u64).to_le_bytes());
        let mut crc = crc32fast::Hasher::new();
        crc.update(&out);
        crc.update(&packed);
        out.extend_from_slice(&crc.finalize().to_le_bytes());
        out.extend_from_slice(&packed);
        out
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]

        /// The reader never panics: on arbitrary bytes, on a real file with bytes flipped or
        /// cut, and on payloads that pass the checksum but are damaged inside (so the
        /// decoding and the state's check are reached).
        #[test]
        fn the_reader_never_panics(
            noise in proptest::collection::vec(any::<u8>(), 0..512),
            flips in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..8),
            cut in any::<prop::sample::Index>(),
        ) {
            let _ = decode(&noise);
            let good = file_of(&sample_checkpoint());
            let mut bad = good.clone();
            let (at, x) = &flips[0];
            let k = at.index(bad.len());
            bad[k] ^= x | 1;
            prop_assert!(decode(&bad).is_err());
            for (at, x) in &flips[1..] {
                let k = at.index(bad.len());
                bad[k] ^= x | 1;
            }
            let _ = decode(&bad);
            prop_assert!(decode(&good[..cut.index(good.len())]).is_err());
            let mut raw = bytes_of(&sample_checkpoint());
            for (at, x) in &flips {
                let k = at.index(raw.len());
                raw[k] ^= x | 1;
            }
            for forged in [forge(&raw), forge(&raw[..cut.index(raw.len())]), forge(&noise)] {
                if let Ok(c) = decode(&forged) {
                    let _ = Simulation::restore(c.snapshot);
                }
            }
        }
    }
}
