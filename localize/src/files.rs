//! Safe file output and WAV input/output.
//!
//! Every file is written to a temporary name beside its destination and renamed into place
//! when complete, so an interrupted run never leaves a file that looks finished, and an
//! existing file is replaced only by a whole new one.

use crate::error::{LocalizeError, Result};
use std::io::Write;
use std::path::{Path, PathBuf};

fn temp_path(path: &Path) -> PathBuf {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    path.with_file_name(format!(".{name}.{}.tmp", std::process::id()))
}

/// Writes a file through `fill`, atomically (temporary file, then rename).
pub fn write_atomic(path: &Path, fill: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> std::io::Result<()>) -> Result<()> {
    let tmp = temp_path(path);
    let result = (|| {
        let file = std::fs::File::create(&tmp)?;
        let mut w = std::io::BufWriter::new(file);
        fill(&mut w)?;
        w.flush()?;
        w.get_ref().sync_all()?;
        drop(w);
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(LocalizeError::io(path, e));
    }
    Ok(())
}

/// Writes bytes atomically.
pub fn write_bytes_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    write_atomic(path, |w| w.write_all(bytes))
}

/// Writes a value as pretty JSON, atomically.
pub fn write_json_atomic<T: serde::Serialize>(path: &Path, value: &T) -> Result<()> {
    let text = serde_json::to_string_pretty(value).map_err(|e| LocalizeError::invalid(path, e.to_string()))?;
    write_bytes_atomic(path, text.as_bytes())
}

/// Largest text file (layout, survey.toml, echoes.json, truth.json, reflection table) read, in
/// bytes: 64 MiB, a hundred times the echoes of a 7.5 km survey. A larger file is refused
/// before it is read, so that a wrong path (`/dev/zero`, a disk image) costs nothing.
pub const MAX_TEXT_BYTES: u64 = 64 << 20;

/// Largest WAV file read, in samples: 2²⁵ (35 minutes at 16 kHz, 256 MiB as f64). Longer
/// recordings are refused from their header, before their samples are read.
pub const MAX_WAV_SAMPLES: u32 = 1 << 25;

/// Refuses anything but a regular file (a FIFO would block the reader forever, a device would
/// never end).
pub fn check_regular_file(path: &Path) -> Result<()> {
    let meta = std::fs::metadata(path).map_err(|e| LocalizeError::io(path, e))?;
    if meta.is_file() {
        Ok(())
    } else if meta.is_dir() {
        Err(LocalizeError::invalid(path, "is a folder, expected a file"))
    } else {
        Err(LocalizeError::invalid(path, "is not a regular file (a pipe, socket or device); expected a file"))
    }
}

/// Reads a text file of at most [`MAX_TEXT_BYTES`], refusing anything but a regular file.
pub fn read_text(path: &Path) -> Result<String> {
    use std::io::Read;
    check_regular_file(path)?;
    let file = std::fs::File::open(path).map_err(|e| LocalizeError::io(path, e))?;
    let mut bytes = Vec::new();
    // Read one byte past the limit: a file that grew after the check is refused too.
    file.take(MAX_TEXT_BYTES + 1).read_to_end(&mut bytes).map_err(|e| LocalizeError::io(path, e))?;
    if bytes.len() as u64 > MAX_TEXT_BYTES {
        return Err(LocalizeError::invalid(
            path,
            format!("is larger than {} MiB, the most a text file may hold here; is this the right file?", MAX_TEXT_BYTES >> 20),
        ));
    }
    String::from_utf8(bytes).map_err(|e| LocalizeError::invalid(path, format!("is not UTF-8 text: {e}")))
}

/// Reads a JSON file (bounded as [`read_text`]).
pub fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T> {
    let text = read_text(path)?;
    serde_json::from_str(&text).map_err(|e| LocalizeError::invalid(path, e.to_string()))
}

/// Writes mono 32-bit float samples as a WAV file, atomically.
pub fn write_wav_f32(path: &Path, samples: &[f32], sample_rate_hz: u32) -> Result<()> {
    let spec = hound::WavSpec { channels: 1, sample_rate: sample_rate_hz, bits_per_sample: 32, sample_format: hound::SampleFormat::Float };
    write_atomic(path, |w| {
        let mut wav = hound::WavWriter::new(w, spec).map_err(std::io::Error::other)?;
        for &s in samples {
            wav.write_sample(s).map_err(std::io::Error::other)?;
        }
        wav.finalize().map_err(std::io::Error::other)
    })
}

/// A mono recording read from a WAV file.
#[derive(Debug, Clone, PartialEq)]
pub struct Wav {
    /// Samples scaled to ±1 full scale.
    pub samples: Vec<f64>,
    /// Sample rate in Hz.
    pub sample_rate_hz: u32,
}

/// Reads a mono WAV file (integer or float samples, scaled to ±1). Rejects anything but a
/// regular file, multichannel files, files longer than [`MAX_WAV_SAMPLES`], empty files and
/// non-finite samples, naming the file.
pub fn read_wav(path: &Path) -> Result<Wav> {
    check_regular_file(path)?;
    let reader = hound::WavReader::open(path).map_err(|e| match e {
        hound::Error::IoError(io) => LocalizeError::io(path, io),
        other => LocalizeError::invalid(path, format!("not a readable WAV file: {other}")),
    })?;
    let spec = reader.spec();
    if spec.channels != 1 {
        return Err(LocalizeError::invalid(path, format!("expected a mono recording, the file has {} channels", spec.channels)));
    }
    if reader.len() > MAX_WAV_SAMPLES {
        return Err(LocalizeError::invalid(
            path,
            format!("holds {} samples, more than the {MAX_WAV_SAMPLES} a recording may hold here", reader.len()),
        ));
    }
    let bad = |e: hound::Error| LocalizeError::invalid(path, format!("damaged WAV data: {e}"));
    let samples: Vec<f64> = match spec.sample_format {
        hound::SampleFormat::Float => {
            reader.into_samples::<f32>().map(|s| s.map(f64::from)).collect::<std::result::Result<_, _>>().map_err(bad)?
        }
        hound::SampleFormat::Int => {
            let scale = 2f64.powi(spec.bits_per_sample as i32 - 1);
            reader.into_samples::<i32>().map(|s| s.map(|v| v as f64 / scale)).collect::<std::result::Result<_, _>>().map_err(bad)?
        }
    };
    if samples.is_empty() {
        return Err(LocalizeError::invalid(path, "the recording has no samples"));
    }
    if let Some(i) = samples.iter().position(|s| !s.is_finite()) {
        return Err(LocalizeError::invalid(path, format!("sample {i} is not a finite number (NaN or infinity)")));
    }
    Ok(Wav { samples, sample_rate_hz: spec.sample_rate })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wav_round_trip_and_nan_rejection() {
        let dir = std::env::temp_dir().join(format!("echopipe-files-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("a.wav");
        let x: Vec<f32> = (0..100).map(|i| (i as f32 * 0.1).sin() * 0.5).collect();
        write_wav_f32(&p, &x, 16000).unwrap();
        let w = read_wav(&p).unwrap();
        assert_eq!(w.sample_rate_hz, 16000);
        assert!(w.samples.iter().zip(&x).all(|(a, b)| (*a - *b as f64).abs() < 1e-7));
        let mut y = x.clone();
        y[7] = f32::NAN;
        write_wav_f32(&p, &y, 16000).unwrap();
        let e = read_wav(&p).unwrap_err().to_string();
        assert!(e.contains("a.wav") && e.contains("sample 7"), "{e}");
        let e = read_wav(&dir.join("missing.wav")).unwrap_err().to_string();
        assert!(e.contains("missing.wav"), "{e}");
        // No temporary files are left behind.
        assert!(std::fs::read_dir(&dir).unwrap().all(|e| !e.unwrap().file_name().to_string_lossy().ends_with(".tmp")));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
