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

/// The bytes of a CSV table: the header row `columns`, then one row per item of `rows` (fields
/// named by their serde names, which must be `columns` in order; a `None` is an empty field,
/// which pandas reads as NaN). A table without rows still has its header, so that it loads as
/// an empty table rather than failing.
pub fn csv_bytes<T: serde::Serialize>(path: &Path, columns: &[&str], rows: impl IntoIterator<Item = T>) -> Result<Vec<u8>> {
    let bad = |e: String| LocalizeError::invalid(path, format!("cannot be written as CSV: {e}"));
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut any = false;
    for r in rows {
        w.serialize(r).map_err(|e| bad(e.to_string()))?;
        any = true;
    }
    if !any {
        w.write_record(columns).map_err(|e| bad(e.to_string()))?;
    }
    let bytes = w.into_inner().map_err(|e| bad(e.to_string()))?;
    let header = bytes.split(|&b| b == b'\n').next().unwrap_or_default();
    if header != columns.join(",").as_bytes() {
        return Err(bad(format!("its rows have the columns `{}`, not `{}`", String::from_utf8_lossy(header), columns.join(","))));
    }
    Ok(bytes)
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

/// How a written WAV stores its samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SampleFormat {
    /// 32-bit IEEE float with the plain float header (format tag 3), exact for the simulator's
    /// f32 samples (default).
    #[default]
    F32,
    /// 16-bit PCM (format tag 1), what Python's `wave` module and most recorders read; samples
    /// rounded to 1/32768 of full scale and clipped to [−1, 1 − 2⁻¹⁵] (full scale read back as
    /// ±1 the way [`read_wav`] and most readers scale, by 2¹⁵).
    Pcm16,
    /// 24-bit PCM (WAVE_FORMAT_EXTENSIBLE, which 24-bit PCM requires); rounded to 2⁻²³.
    Pcm24,
}

/// Writes mono samples (full scale ±1) as a WAV file in `format`, atomically.
pub fn write_wav(path: &Path, samples: &[f32], sample_rate_hz: u32, format: SampleFormat) -> Result<()> {
    let bits = match format {
        SampleFormat::F32 => return write_wav_f32(path, samples, sample_rate_hz),
        SampleFormat::Pcm16 => 16,
        SampleFormat::Pcm24 => 24,
    };
    let spec = hound::WavSpec { channels: 1, sample_rate: sample_rate_hz, bits_per_sample: bits, sample_format: hound::SampleFormat::Int };
    let full = 1i32 << (bits - 1);
    write_atomic(path, |w| {
        let mut wav = hound::WavWriter::new(w, spec).map_err(std::io::Error::other)?;
        for &s in samples {
            let v = (f64::from(s) * f64::from(full)).round().clamp(-f64::from(full), f64::from(full - 1));
            wav.write_sample(v as i32).map_err(std::io::Error::other)?;
        }
        wav.finalize().map_err(std::io::Error::other)
    })
}

/// Writes mono 32-bit float samples as a WAV file with the plain IEEE-float header (format tag
/// 3, a `fact` chunk with the sample count), atomically. Written by hand: hound writes float
/// only as WAVE_FORMAT_EXTENSIBLE, which many readers refuse.
pub fn write_wav_f32(path: &Path, samples: &[f32], sample_rate_hz: u32) -> Result<()> {
    let data_bytes = u32::try_from(samples.len() * 4)
        .ok()
        .filter(|b| *b <= u32::MAX - 64)
        .ok_or_else(|| LocalizeError::invalid(path, format!("{} samples do not fit in a WAV file (4 GB)", samples.len())))?;
    write_atomic(path, |w| {
        w.write_all(b"RIFF")?;
        w.write_all(&(4 + 26 + 12 + 8 + data_bytes).to_le_bytes())?;
        w.write_all(b"WAVEfmt ")?;
        w.write_all(&18u32.to_le_bytes())?;
        w.write_all(&3u16.to_le_bytes())?; // WAVE_FORMAT_IEEE_FLOAT
        w.write_all(&1u16.to_le_bytes())?; // mono
        w.write_all(&sample_rate_hz.to_le_bytes())?;
        w.write_all(&(sample_rate_hz * 4).to_le_bytes())?; // bytes per second
        w.write_all(&4u16.to_le_bytes())?; // block align
        w.write_all(&32u16.to_le_bytes())?; // bits per sample
        w.write_all(&0u16.to_le_bytes())?; // no extension
        w.write_all(b"fact")?;
        w.write_all(&4u32.to_le_bytes())?;
        w.write_all(&(samples.len() as u32).to_le_bytes())?;
        w.write_all(b"data")?;
        w.write_all(&data_bytes.to_le_bytes())?;
        for &s in samples {
            w.write_all(&s.to_le_bytes())?;
        }
        Ok(())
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

    /// Each sample format reads back within its quantisation step, with the header its readers
    /// expect: plain IEEE float (tag 3), plain PCM (tag 1) for 16 bits, extensible for 24.
    #[test]
    fn every_sample_format_round_trips_with_its_header() {
        let dir = std::env::temp_dir().join(format!("echopipe-formats-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let x: Vec<f32> = (0..1000).map(|i| (i as f32 * 0.037).sin() * 0.9).chain([1.5, -2.0]).collect();
        for (format, tag, step) in
            [(SampleFormat::F32, 3u16, 0.0), (SampleFormat::Pcm16, 1, 2f64.powi(-15)), (SampleFormat::Pcm24, 0xfffe, 2f64.powi(-23))]
        {
            let p = dir.join(format!("{format:?}.wav"));
            write_wav(&p, &x, 8000, format).unwrap();
            let bytes = std::fs::read(&p).unwrap();
            assert_eq!(u16::from_le_bytes([bytes[20], bytes[21]]), tag, "{format:?}");
            let w = read_wav(&p).unwrap();
            assert_eq!((w.sample_rate_hz, w.samples.len()), (8000, x.len()));
            for (a, b) in x.iter().zip(&w.samples) {
                // PCM clips to full scale; float keeps what it was given.
                let want = if step > 0.0 { f64::from(*a).clamp(-1.0, 1.0 - step) } else { f64::from(*a) };
                assert!((want - b).abs() <= 0.5 * step + 1e-12, "{format:?}: {a} read back as {b}");
            }
        }
        // Stereo is refused, naming the file.
        let p = dir.join("stereo.wav");
        let spec = hound::WavSpec { channels: 2, sample_rate: 8000, bits_per_sample: 16, sample_format: hound::SampleFormat::Int };
        let mut w = hound::WavWriter::create(&p, spec).unwrap();
        (0..20).for_each(|_| w.write_sample(0i16).unwrap());
        w.finalize().unwrap();
        let e = read_wav(&p).unwrap_err().to_string();
        assert!(e.contains("stereo.wav") && e.contains("2 channels"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
