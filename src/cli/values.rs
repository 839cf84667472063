//! The numbers a flag takes, each checked against its range when parsed so that a bad value is
//! refused with the range in the message.

use facetwin::backend::modbus::fault::MAX_REPLY_DELAY_S;
use facetwin::face::config::MAX_SUPPORTS;
use facetwin::scenario::MAX_DURATION_S;

/// Longest side of an image or window [px]: the 2-D texture size every wgpu adapter supports
/// (an 8192² frame with 4× MSAA is already ≈ 1 GiB of render targets).
const MAX_IMAGE_SIDE_PX: u32 = 8192;
/// Most MSAA samples (no adapter offers more than 16).
const MAX_MSAA_SAMPLES: u32 = 16;
/// Most worker threads of `study run --jobs`.
const MAX_JOBS: usize = 1024;
/// Most shards of `study submit --shards`: Slurm's default MaxArraySize (1001) less one.
const MAX_SHARDS: usize = 1000;
/// Most frames `bench render` times.
const MAX_FRAMES: usize = 100_000;
/// Largest emulated sensor noise amplitude [m] (the shipped sensors are ±50 µm).
const MAX_NOISE_M: f64 = 0.01;

/// Parses `WIDTHxHEIGHT`, each side 1 to [`MAX_IMAGE_SIDE_PX`].
pub(crate) fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("size '{s}': expected WIDTHxHEIGHT, e.g. 1280x720"))?;
    let parse = |v: &str| {
        v.trim()
            .parse::<u32>()
            .ok()
            .filter(|n| (1..=MAX_IMAGE_SIDE_PX).contains(n))
            .ok_or_else(|| {
                format!(
                    "size '{s}': '{v}' is not a whole number of px from 1 to {MAX_IMAGE_SIDE_PX}"
                )
            })
    };
    Ok((parse(w)?, parse(h)?))
}

/// A number from `lo` to `hi` (`open_lo`: above `lo`); `unit` for the message.
fn number_in(s: &str, lo: f64, open_lo: bool, hi: f64, unit: &str) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("'{s}' is not a number"))?;
    let low_ok = if open_lo { v > lo } else { v >= lo };
    if v.is_finite() && low_ok && v <= hi {
        Ok(v)
    } else {
        let bracket = if open_lo { '(' } else { '[' };
        Err(format!("must be in {bracket}{lo}, {hi}] {unit} (got {s})"))
    }
}

/// A whole number from `lo` to `hi`.
fn count_in(s: &str, lo: usize, hi: usize) -> Result<usize, String> {
    s.trim()
        .parse::<usize>()
        .ok()
        .filter(|n| (lo..=hi).contains(n))
        .ok_or_else(|| format!("must be a whole number from {lo} to {hi} (got {s})"))
}

/// A run length [s], above 0 and at most [`MAX_DURATION_S`].
pub(crate) fn parse_run_s(s: &str) -> Result<f64, String> {
    number_in(s, 0.0, true, MAX_DURATION_S, "s")
}

/// A pace [simulated s per wall s], above 0 to 1000.
pub(crate) fn parse_pace(s: &str) -> Result<f64, String> {
    number_in(s, 0.0, true, 1000.0, "")
}

/// A publication rate [Hz of simulated time], above 0 to 1000.
#[cfg(feature = "opcua")]
pub(crate) fn parse_rate_hz(s: &str) -> Result<f64, String> {
    number_in(s, 0.0, true, 1000.0, "Hz")
}

/// A calibration segment length [s], 0.05 to 60.
pub(crate) fn parse_segment_s(s: &str) -> Result<f64, String> {
    number_in(s, 0.05, false, 60.0, "s")
}

/// A simulated time [s] from 0 to [`MAX_DURATION_S`].
pub(crate) fn parse_time_s(s: &str) -> Result<f64, String> {
    number_in(s, 0.0, false, MAX_DURATION_S, "s")
}

/// A reply latency [ms] from 0 to [`MAX_REPLY_DELAY_S`].
pub(crate) fn parse_latency_ms(s: &str) -> Result<f64, String> {
    number_in(s, 0.0, false, MAX_REPLY_DELAY_S * 1e3, "ms")
}

/// A noise amplitude [m] from 0 to [`MAX_NOISE_M`].
pub(crate) fn parse_noise_m(s: &str) -> Result<f64, String> {
    number_in(s, 0.0, false, MAX_NOISE_M, "m")
}

/// A number of supports, 1 to [`MAX_SUPPORTS`].
pub(crate) fn parse_supports(s: &str) -> Result<usize, String> {
    count_in(s, 1, MAX_SUPPORTS)
}

/// Worker threads: 0 (every core) to [`MAX_JOBS`].
pub(crate) fn parse_jobs(s: &str) -> Result<usize, String> {
    count_in(s, 0, MAX_JOBS)
}

/// CPUs of a Slurm task: 1 to [`MAX_JOBS`].
pub(crate) fn parse_cpus(s: &str) -> Result<usize, String> {
    count_in(s, 1, MAX_JOBS)
}

/// Shards of a submitted study: 1 to [`MAX_SHARDS`].
pub(crate) fn parse_shards(s: &str) -> Result<u64, String> {
    count_in(s, 1, MAX_SHARDS).map(|n| n as u64)
}

/// Frames to time: 1 to [`MAX_FRAMES`].
pub(crate) fn parse_frames(s: &str) -> Result<usize, String> {
    count_in(s, 1, MAX_FRAMES)
}

/// MSAA samples: 1 to [`MAX_MSAA_SAMPLES`].
pub(crate) fn parse_msaa(s: &str) -> Result<u32, String> {
    count_in(s, 1, MAX_MSAA_SAMPLES as usize).map(|n| n as u32)
}

/// A study shard `K/N`, 1 ≤ K ≤ N.
pub(crate) fn parse_shard(s: &str) -> Result<facetwin::study::Shard, String> {
    facetwin::study::Shard::parse(s).map_err(|_| "must be K/N with 1 ≤ K ≤ N (e.g. 3/8)".into())
}
