//! Weight files: safetensors (written and read through burn-store) with cylstereo metadata.
//!
//! A weight file is a standard safetensors file: an 8-byte little-endian header length `n`, an
//! `n`-byte JSON header (tensor names, dtypes, shapes, byte offsets and a `__metadata__` map of
//! strings), then the raw tensor bytes. cylstereo stores these metadata keys:
//!
//! | key | meaning |
//! |---|---|
//! | `cylstereo.architecture` | always [`ARCHITECTURE`] |
//! | `cylstereo.format` | [`FORMAT_VERSION`] of this layout |
//! | `cylstereo.width` | channel multiplier of [`DispNetConfig`] |
//! | `cylstereo.wrap` | `true` / `false` (wrap padding) |
//! | `cylstereo.input_size` | network cylinder `WxH` in pixels, e.g. `512x128` |
//! | `cylstereo.h_max` | the cylinder's half-height `h_max` (see [`crate::camera::Cylinder`]) |
//! | `cylstereo.training_data` | free text: what it was trained on (`untrained …` for random init) |
//! | `cylstereo.version` | cylstereo version that wrote it |
//!
//! [`read_weights_info`] checks the header itself (so truncated and corrupt files are reported
//! precisely, before any tensor is built); [`load_weights`] then builds the network the
//! metadata describes and fills it through burn-store, refusing missing, unexpected or
//! mis-shaped tensors.

use super::model::{ARCHITECTURE, DispNet, DispNetConfig, check_input_size};
use crate::io::{OutputError, write_atomic};
use burn::store::{ModuleSnapshot, SafetensorsStore};
use burn::tensor::Device;
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Version of the metadata layout above; bumped on incompatible changes.
pub const FORMAT_VERSION: &str = "1";
/// Prefix of cylstereo's metadata keys (burn-store adds its own `format`, `producer`, `version`).
const PREFIX: &str = "cylstereo.";
/// Size of the safetensors header-length field.
const LEN_BYTES: usize = 8;
/// Largest header accepted (the safetensors crate's own limit): guards against a corrupt length
/// making us allocate gigabytes.
const MAX_HEADER: u64 = 100_000_000;

/// What a weight file says about itself.
#[derive(Debug, Clone, PartialEq)]
pub struct WeightsInfo {
    /// Architecture hyper-parameters.
    pub config: DispNetConfig,
    /// Network cylinder `(width, height)` in pixels.
    pub input_size: (u32, u32),
    /// Cylinder half-height `h_max` the network was trained on.
    pub h_max: f64,
    /// What the weights were trained on (free text).
    pub training_data: String,
    /// cylstereo version that wrote the file.
    pub version: String,
}

/// Weight-file errors; each names the file.
#[derive(Debug, thiserror::Error)]
pub enum WeightsError {
    /// The file could not be read.
    #[error("{}: cannot read weights", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The file ends before its header or tensor data does.
    #[error("{}: truncated weights file: {detail}", path.display())]
    Truncated {
        /// The file.
        path: PathBuf,
        /// What is missing.
        detail: String,
    },
    /// The header is not valid safetensors JSON.
    #[error("{}: corrupt weights file (not safetensors): {detail}", path.display())]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        detail: String,
    },
    /// A safetensors file, but not a cylstereo depth network.
    #[error("{}: wrong architecture: expected `{}`, found {found}", path.display(), ARCHITECTURE)]
    WrongArchitecture {
        /// The file.
        path: PathBuf,
        /// What the file says (or that it says nothing).
        found: String,
    },
    /// A metadata entry is missing or malformed.
    #[error("{}: bad metadata `{}{key}`: {detail}", path.display(), PREFIX)]
    BadMetadata {
        /// The file.
        path: PathBuf,
        /// Key without the prefix.
        key: &'static str,
        /// What is wrong.
        detail: String,
    },
    /// Tensors the architecture needs are not in the file.
    #[error("{}: {} tensor(s) missing, e.g. {}", path.display(), .names.len(), .names.iter().take(3).cloned().collect::<Vec<_>>().join(", "))]
    MissingTensors {
        /// The file.
        path: PathBuf,
        /// Missing tensor names.
        names: Vec<String>,
    },
    /// Tensors the architecture does not have are in the file.
    #[error("{}: {} unexpected tensor(s) (a different architecture?), e.g. {}", path.display(), .names.len(), .names.iter().take(3).cloned().collect::<Vec<_>>().join(", "))]
    UnexpectedTensors {
        /// The file.
        path: PathBuf,
        /// Extra tensor names.
        names: Vec<String>,
    },
    /// Tensors with the wrong shape or dtype, or that failed to decode.
    #[error("{}: tensors do not fit the architecture: {}", path.display(), .problems.join("; "))]
    BadTensors {
        /// The file.
        path: PathBuf,
        /// One line per tensor.
        problems: Vec<String>,
    },
    /// burn-store refused the file.
    #[error("{}: cannot load weights: {message}", path.display())]
    Store {
        /// The file.
        path: PathBuf,
        /// burn-store's message.
        message: String,
    },
    /// The output could not be written.
    #[error(transparent)]
    Output(#[from] OutputError),
}

impl WeightsInfo {
    /// Metadata for an untrained network built by `init-weights`.
    pub fn untrained(config: DispNetConfig, input_size: (u32, u32), h_max: f64, seed: u64) -> Self {
        Self {
            config,
            input_size,
            h_max,
            training_data: format!("untrained (random initialisation, seed {seed})"),
            version: env!("CARGO_PKG_VERSION").to_string(),
        }
    }

    fn to_metadata(&self) -> Vec<(String, String)> {
        let (w, h) = self.input_size;
        [
            ("architecture", ARCHITECTURE.to_string()),
            ("format", FORMAT_VERSION.to_string()),
            ("width", self.config.width.to_string()),
            ("wrap", self.config.wrap.to_string()),
            ("input_size", format!("{w}x{h}")),
            ("h_max", self.h_max.to_string()),
            ("training_data", self.training_data.clone()),
            ("version", self.version.clone()),
        ]
        .into_iter()
        .map(|(k, v)| (format!("{PREFIX}{k}"), v))
        .collect()
    }

    fn from_metadata(path: &Path, meta: &BTreeMap<String, String>) -> Result<Self, WeightsError> {
        let get = |key: &'static str| {
            meta.get(&format!("{PREFIX}{key}")).ok_or_else(|| WeightsError::BadMetadata {
                path: path.to_path_buf(),
                key,
                detail: "missing".into(),
            })
        };
        let bad =
            |key: &'static str, detail: String| WeightsError::BadMetadata { path: path.to_path_buf(), key, detail };
        match meta.get(&format!("{PREFIX}architecture")) {
            Some(a) if a == ARCHITECTURE => {}
            found => {
                return Err(WeightsError::WrongArchitecture {
                    path: path.to_path_buf(),
                    found: found.map_or("no cylstereo metadata".into(), |a| format!("`{a}`")),
                });
            }
        }
        let format = get("format")?;
        if format != FORMAT_VERSION {
            return Err(bad("format", format!("version {format}, this build reads {FORMAT_VERSION}")));
        }
        let width: f64 = get("width")?.parse().map_err(|e| bad("width", format!("{e}")))?;
        if !(width.is_finite() && width > 0.0) {
            return Err(bad("width", format!("{width} is not a positive multiplier")));
        }
        let wrap: bool = get("wrap")?.parse().map_err(|e| bad("wrap", format!("{e}")))?;
        let size = get("input_size")?;
        let input_size = crate::pano::parse_size(size).map_err(|e| bad("input_size", e.to_string()))?;
        check_input_size(input_size.0 as usize, input_size.1 as usize).map_err(|e| bad("input_size", e))?;
        let h_max: f64 = get("h_max")?.parse().map_err(|e| bad("h_max", format!("{e}")))?;
        if !(h_max.is_finite() && h_max > 0.0) {
            return Err(bad("h_max", format!("{h_max} is not positive")));
        }
        Ok(Self {
            config: DispNetConfig { width, wrap },
            input_size,
            h_max,
            training_data: get("training_data")?.clone(),
            version: get("version")?.clone(),
        })
    }
}

/// Serialises `model` with `info` as metadata to safetensors bytes.
pub fn weights_to_bytes(model: &DispNet, info: &WeightsInfo) -> Result<Vec<u8>, WeightsError> {
    let label = Path::new("<memory>");
    let mut store = SafetensorsStore::from_bytes(None);
    for (k, v) in info.to_metadata() {
        store = store.metadata(k, v);
    }
    model.save_into(&mut store).map_err(|e| store_err(label, e))?;
    store.get_bytes().map_err(|e| store_err(label, e))
}

/// Writes `model` and `info` to `path` atomically (refusing to overwrite unless `force`).
pub fn save_weights(path: &Path, model: &DispNet, info: &WeightsInfo, force: bool) -> Result<(), WeightsError> {
    let bytes = weights_to_bytes(model, info)?;
    write_atomic(path, force, |f| std::io::Write::write_all(f, &bytes).map_err(|e| e.to_string()))?;
    Ok(())
}

/// Reads only the header of a weight file: checks it is complete, valid safetensors and a
/// cylstereo DispNet, and returns its metadata.
pub fn read_weights_info(path: &Path) -> Result<WeightsInfo, WeightsError> {
    let bytes = read_file(path)?;
    parse_header(path, &bytes)
}

/// Loads the network a weight file describes onto `device`. `source` names the bytes in
/// messages (a path, or the bundled model's name).
pub fn load_weights_bytes(
    source: &Path,
    bytes: Vec<u8>,
    device: &Device,
) -> Result<(DispNet, WeightsInfo), WeightsError> {
    let info = parse_header(source, &bytes)?;
    let mut model = info.config.init(device);
    let mut store = SafetensorsStore::from_bytes(Some(bytes)).validate(false).allow_partial(true);
    let result = model.load_from(&mut store).map_err(|e| store_err(source, e))?;
    let path = source.to_path_buf();
    if !result.errors.is_empty() {
        let problems = result.errors.iter().map(ToString::to_string).collect();
        return Err(WeightsError::BadTensors { path, problems });
    }
    if !result.missing.is_empty() {
        let names = result.missing.into_iter().map(|(name, _)| name).collect();
        return Err(WeightsError::MissingTensors { path, names });
    }
    if !result.unused.is_empty() {
        return Err(WeightsError::UnexpectedTensors { path, names: result.unused });
    }
    Ok((model, info))
}

/// [`load_weights_bytes`] on a file.
pub fn load_weights(path: &Path, device: &Device) -> Result<(DispNet, WeightsInfo), WeightsError> {
    load_weights_bytes(path, read_file(path)?, device)
}

fn read_file(path: &Path) -> Result<Vec<u8>, WeightsError> {
    std::fs::read(path).map_err(|source| WeightsError::Io { path: path.to_path_buf(), source })
}

fn store_err(path: &Path, e: impl std::fmt::Display) -> WeightsError {
    WeightsError::Store { path: path.to_path_buf(), message: e.to_string() }
}

/// Validates the safetensors framing (header length, JSON, tensor byte ranges within the file)
/// and extracts the cylstereo metadata.
fn parse_header(path: &Path, bytes: &[u8]) -> Result<WeightsInfo, WeightsError> {
    let truncated = |detail: String| WeightsError::Truncated { path: path.to_path_buf(), detail };
    let corrupt = |detail: String| WeightsError::Corrupt { path: path.to_path_buf(), detail };
    let Some(len_bytes) = bytes.get(..LEN_BYTES) else {
        return Err(truncated(format!("{} bytes, shorter than the {LEN_BYTES}-byte header length", bytes.len())));
    };
    let n = u64::from_le_bytes(len_bytes.try_into().expect("8 bytes"));
    if n > MAX_HEADER {
        return Err(corrupt(format!("header length {n} bytes is implausible")));
    }
    let header_end = LEN_BYTES + n as usize;
    let Some(header) = bytes.get(LEN_BYTES..header_end) else {
        return Err(truncated(format!("header needs {header_end} bytes, file has {}", bytes.len())));
    };
    let header: serde_json::Map<String, Value> =
        serde_json::from_slice(header).map_err(|e| corrupt(format!("header is not JSON: {e}")))?;
    let data_len = bytes.len() - header_end;
    let mut metadata = BTreeMap::new();
    let mut ranges = Vec::with_capacity(header.len());
    for (name, entry) in &header {
        if name == "__metadata__" {
            let Value::Object(map) = entry else {
                return Err(corrupt("`__metadata__` is not an object".into()));
            };
            for (k, v) in map {
                let Value::String(v) = v else {
                    return Err(corrupt(format!("metadata `{k}` is not a string")));
                };
                metadata.insert(k.clone(), v.clone());
            }
            continue;
        }
        let offset = |i| entry.get("data_offsets").and_then(|o| o.get(i)).and_then(Value::as_u64);
        let (Some(start), Some(end)) = (offset(0), offset(1)) else {
            return Err(corrupt(format!("tensor `{name}` has no data_offsets")));
        };
        ranges.push((start, end, name));
    }
    // Safetensors tensors tile the data section exactly, in offset order.
    ranges.sort_unstable();
    let mut at = 0;
    for (start, end, name) in ranges {
        if start != at || end < start {
            return Err(corrupt(format!("tensor `{name}` has bytes {start}..{end}, expected to start at {at}")));
        }
        at = end;
    }
    if at > data_len as u64 {
        return Err(truncated(format!("tensor data needs {at} bytes, file has {data_len}")));
    }
    if at < data_len as u64 {
        return Err(corrupt(format!("{} bytes after the last tensor", data_len as u64 - at)));
    }
    WeightsInfo::from_metadata(path, &metadata)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A tiny network's weight bytes with metadata entry `key` replaced by `value`.
    fn with_metadata(key: &str, value: &str) -> Vec<u8> {
        let config = DispNetConfig::new(0.03);
        let model = config.init(&Device::flex());
        let bytes = weights_to_bytes(&model, &WeightsInfo::untrained(config, (128, 32), 1.0, 0)).unwrap();
        let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
        let mut header: serde_json::Map<String, Value> = serde_json::from_slice(&bytes[8..8 + n]).unwrap();
        header["__metadata__"][format!("{PREFIX}{key}")] = Value::from(value);
        let h = serde_json::to_vec(&header).unwrap();
        let mut out = (h.len() as u64).to_le_bytes().to_vec();
        out.extend_from_slice(&h);
        out.extend_from_slice(&bytes[8 + n..]);
        out
    }

    fn bad_key(bytes: &[u8]) -> Option<&'static str> {
        match parse_header(Path::new("w.safetensors"), bytes) {
            Err(WeightsError::BadMetadata { key, .. }) => Some(key),
            _ => None,
        }
    }

    #[test]
    fn round_trips_in_memory() {
        let bytes = with_metadata("training_data", "town drives v1");
        let (model, info) = load_weights_bytes(Path::new("w"), bytes, &Device::flex()).unwrap();
        assert_eq!(info.training_data, "town drives v1");
        assert_eq!((info.input_size, info.config), ((128, 32), DispNetConfig::new(0.03)));
        assert_eq!(model.encoder.len(), 7);
    }

    #[test]
    fn malformed_metadata_names_the_key() {
        assert_eq!(bad_key(&with_metadata("format", "2")), Some("format"));
        assert_eq!(bad_key(&with_metadata("width", "-1")), Some("width"));
        assert_eq!(bad_key(&with_metadata("width", "wide")), Some("width"));
        assert_eq!(bad_key(&with_metadata("wrap", "maybe")), Some("wrap"));
        assert_eq!(bad_key(&with_metadata("input_size", "500x128")), Some("input_size"));
        assert_eq!(bad_key(&with_metadata("h_max", "0")), Some("h_max"));
        assert_eq!(bad_key(&with_metadata("h_max", "1.0")), None);
    }

    #[test]
    fn implausible_header_length_is_corrupt_not_an_allocation() {
        let mut bytes = with_metadata("h_max", "1.0");
        bytes[..8].copy_from_slice(&u64::MAX.to_le_bytes());
        assert!(matches!(parse_header(Path::new("w"), &bytes), Err(WeightsError::Corrupt { .. })));
    }
}
