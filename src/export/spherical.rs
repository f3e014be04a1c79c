//! Google's Spherical Video V2 metadata in an MP4 file: what YouTube, Meta Quest's player and
//! other headset players read to play a video as 360° (and as stereo).
//!
//! The specification (github.com/google/spatial-media, `docs/spherical-video-v2-rfc.md`) puts two
//! boxes inside the video track's sample entry (`moov/trak/mdia/minf/stbl/stsd/avc1`, or `hvc1`,
//! `hev1`, …), after the codec's own configuration boxes:
//!
//! - `st3d` (a full box): one byte of stereo mode, 0 mono, **1 top-bottom** (the left eye on
//!   top), 2 left-right;
//! - `sv3d`: `svhd` (a full box with the metadata source, a NUL-terminated string) and `proj`,
//!   which holds `prhd` (a full box: pose yaw, pitch and roll, 16.16 fixed-point degrees) and
//!   `equi` (a full box: the projection bounds top, bottom, left, right as 0.32 fixed-point
//!   fractions of the frame; all 0 = the whole frame is the equirectangular panorama).
//!
//! [`inject_spherical`] rewrites `moov` with these boxes (replacing any there were), and, when
//! `moov` comes before the media data (a "fast start" file), moves every chunk offset of every
//! track (`stco`, `co64`) that points past `moov` by the bytes `moov` grew. Everything else is
//! copied byte for byte, streamed, so a file of any size needs only its `moov` in memory.
//!
//! ```
//! use cylstereo::export::spherical::{SphericalLayout, spherical_boxes};
//! let boxes = spherical_boxes(SphericalLayout::TopBottom);
//! assert_eq!(&boxes[4..8], b"st3d");
//! assert_eq!(boxes[12], 1); // top-bottom
//! ```

use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// How the eyes share a frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SphericalLayout {
    /// One panorama (`st3d` stereo mode 0).
    Mono,
    /// Over-under, left eye on top (`st3d` stereo mode 1).
    TopBottom,
    /// Side by side, left eye on the left (`st3d` stereo mode 2).
    LeftRight,
}

impl SphericalLayout {
    /// The `st3d` stereo mode byte.
    fn stereo_mode(self) -> u8 {
        match self {
            Self::Mono => 0,
            Self::TopBottom => 1,
            Self::LeftRight => 2,
        }
    }
}

/// Why the metadata could not be written.
#[derive(Debug, thiserror::Error)]
pub enum SphericalError {
    /// The file could not be read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The MP4 file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The file is not an MP4 this module understands.
    #[error("{}: not a usable MP4 file: {what}", path.display())]
    Malformed {
        /// The MP4 file.
        path: PathBuf,
        /// What is wrong.
        what: String,
    },
}

/// The metadata source written into `svhd`.
const SOURCE: &str = concat!("cylstereo ", env!("CARGO_PKG_VERSION"));
/// Sample-entry types of video codecs whose entries may carry the boxes (ISO 14496-12/-15).
const VIDEO_ENTRIES: [&[u8; 4]; 6] = [b"avc1", b"avc3", b"hvc1", b"hev1", b"vp09", b"av01"];
/// Bytes of a `VisualSampleEntry` between its box header and its child boxes (ISO 14496-12
/// §12.1.3: reserved, data reference index, sizes, resolutions, frame count, compressor name,
/// depth, pre-defined).
const VISUAL_ENTRY_FIELDS: usize = 78;
/// Boxes `inject_spherical` descends through on the way to the sample entry and the chunk offsets.
const CONTAINERS: [&[u8; 4]; 4] = [b"trak", b"mdia", b"minf", b"stbl"];

/// A box of `kind` around `payload` (32-bit size; payloads of `moov` and below stay far under
/// 4 GiB).
fn make_box(kind: &[u8; 4], payload: &[u8]) -> Vec<u8> {
    let mut b = Vec::with_capacity(payload.len() + 8);
    b.extend_from_slice(&((payload.len() + 8) as u32).to_be_bytes());
    b.extend_from_slice(kind);
    b.extend_from_slice(payload);
    b
}

/// A full box (version 0, flags 0) of `kind` around `payload`.
fn make_full_box(kind: &[u8; 4], payload: &[u8]) -> Vec<u8> {
    make_box(kind, &[&[0u8; 4][..], payload].concat())
}

/// The `st3d` box followed by the `sv3d` box of an equirectangular frame in `layout`, as they go
/// into a video sample entry.
pub fn spherical_boxes(layout: SphericalLayout) -> Vec<u8> {
    let st3d = make_full_box(b"st3d", &[layout.stereo_mode()]);
    let svhd = make_full_box(b"svhd", &[SOURCE.as_bytes(), &[0]].concat());
    let prhd = make_full_box(b"prhd", &[0u8; 12]);
    let equi = make_full_box(b"equi", &[0u8; 16]);
    let proj = make_box(b"proj", &[prhd, equi].concat());
    let sv3d = make_box(b"sv3d", &[svhd, proj].concat());
    [st3d, sv3d].concat()
}

/// One box inside a buffer: its type and where its header and payload lie.
#[derive(Debug, Clone, Copy)]
struct BoxAt {
    kind: [u8; 4],
    start: usize,
    payload: usize,
    end: usize,
}

/// The boxes filling `buf[from..to]`.
fn children(buf: &[u8], from: usize, to: usize) -> Result<Vec<BoxAt>, String> {
    let mut out = Vec::new();
    let mut at = from;
    while at < to {
        if to - at < 8 {
            return Err(format!("{} stray bytes at the end of a box", to - at));
        }
        let size32 = u32::from_be_bytes(buf[at..at + 4].try_into().expect("4 bytes"));
        let kind: [u8; 4] = buf[at + 4..at + 8].try_into().expect("4 bytes");
        let (size, header) = match size32 {
            0 => (to - at, 8),
            1 => {
                let large = buf.get(at + 8..at + 16).ok_or("a 64-bit box size past the end")?;
                (u64::from_be_bytes(large.try_into().expect("8 bytes")) as usize, 16)
            }
            s => (s as usize, 8),
        };
        if size < header || size > to - at {
            return Err(format!("box '{}' of {size} bytes does not fit its parent", String::from_utf8_lossy(&kind)));
        }
        out.push(BoxAt { kind, start: at, payload: at + header, end: at + size });
        at += size;
    }
    Ok(out)
}

/// A `trak`'s rewritten payload: chunk offsets at or past `moved_from` shifted by `shift`, and
/// the spherical boxes in its sample entry if it is the video track.
struct TrackEdit<'a> {
    boxes: &'a [u8],
    moved_from: u64,
    shift: i64,
    video_tracks: usize,
}

impl TrackEdit<'_> {
    /// `buf[b]` rewritten: containers descended, `hdlr` read, `stsd` and chunk offsets edited.
    fn edit(&mut self, buf: &[u8], b: BoxAt, is_video: bool) -> Result<Vec<u8>, String> {
        if CONTAINERS.contains(&&b.kind) {
            let kids = children(buf, b.payload, b.end)?;
            // A track is video when its media handler is 'vide' (mdia/hdlr, ISO 14496-12 §8.4.3).
            let video = is_video
                || kids.iter().any(|k| &k.kind == b"hdlr" && buf.get(k.payload + 8..k.payload + 12) == Some(b"vide"));
            let mut payload = Vec::with_capacity(b.end - b.payload);
            for k in kids {
                payload.extend(self.edit(buf, k, video)?);
            }
            return Ok(make_box(&b.kind, &payload));
        }
        match &b.kind {
            b"stsd" if is_video => self.edit_stsd(buf, b),
            b"stco" | b"co64" => self.shift_offsets(buf, b),
            _ => Ok(buf[b.start..b.end].to_vec()),
        }
    }

    /// The sample descriptions with the spherical boxes in each video entry.
    fn edit_stsd(&mut self, buf: &[u8], b: BoxAt) -> Result<Vec<u8>, String> {
        let head = b.payload + 8; // version/flags, entry count
        if head > b.end {
            return Err("a truncated 'stsd' box".into());
        }
        let mut payload = buf[b.payload..head].to_vec();
        for e in children(buf, head, b.end)? {
            let fields = e.payload + VISUAL_ENTRY_FIELDS;
            if !VIDEO_ENTRIES.contains(&&e.kind) || fields > e.end {
                payload.extend_from_slice(&buf[e.start..e.end]);
                continue;
            }
            let mut entry = buf[e.payload..fields].to_vec();
            for k in children(buf, fields, e.end)? {
                if &k.kind != b"st3d" && &k.kind != b"sv3d" {
                    entry.extend_from_slice(&buf[k.start..k.end]);
                }
            }
            entry.extend_from_slice(self.boxes);
            payload.extend(make_box(&e.kind, &entry));
            self.video_tracks += 1;
        }
        Ok(make_box(&b.kind, &payload))
    }

    /// `stco` (32-bit) or `co64` (64-bit) with every offset at or past `moved_from` shifted.
    fn shift_offsets(&self, buf: &[u8], b: BoxAt) -> Result<Vec<u8>, String> {
        let wide = &b.kind == b"co64";
        let width = if wide { 8 } else { 4 };
        let head = b.payload + 8;
        let count = buf
            .get(b.payload + 4..head)
            .map(|c| u32::from_be_bytes(c.try_into().expect("4 bytes")) as usize)
            .ok_or("a truncated chunk offset box")?;
        if head + count * width > b.end {
            return Err(format!("a chunk offset box listing {count} offsets that do not fit it"));
        }
        let mut payload = buf[b.payload..b.end].to_vec();
        for i in 0..count {
            let at = 8 + i * width;
            let field = &mut payload[at..at + width];
            let old = if wide {
                u64::from_be_bytes((&*field).try_into().expect("8 bytes"))
            } else {
                u64::from(u32::from_be_bytes((&*field).try_into().expect("4 bytes")))
            };
            if old < self.moved_from {
                continue;
            }
            let new = old.checked_add_signed(self.shift).ok_or("a chunk offset out of range")?;
            if wide {
                field.copy_from_slice(&new.to_be_bytes());
            } else {
                let new = u32::try_from(new).map_err(|_| "a 32-bit chunk offset past 4 GiB after the edit")?;
                field.copy_from_slice(&new.to_be_bytes());
            }
        }
        Ok(make_box(&b.kind, &payload))
    }
}

/// `moov` rewritten with the spherical boxes (see the module docs), `moved_from`/`shift` as in
/// [`TrackEdit`]; also how many video sample entries got them.
fn edit_moov(moov: &[u8], boxes: &[u8], moved_from: u64, shift: i64) -> Result<(Vec<u8>, usize), String> {
    let top = children(moov, 0, moov.len())?;
    let [m] = top.as_slice() else { return Err("'moov' is not one box".into()) };
    let mut edit = TrackEdit { boxes, moved_from, shift, video_tracks: 0 };
    let mut payload = Vec::with_capacity(moov.len() + boxes.len());
    for k in children(moov, m.payload, m.end)? {
        payload.extend(if &k.kind == b"trak" { edit.edit(moov, k, false)? } else { moov[k.start..k.end].to_vec() });
    }
    Ok((make_box(b"moov", &payload), edit.video_tracks))
}

/// Copies the MP4 file `src` to `out` with Spherical Video V2 metadata for an equirectangular
/// frame in `layout` in every video track (see the module docs).
pub fn inject_spherical(src: &Path, out: &mut dyn Write, layout: SphericalLayout) -> Result<(), SphericalError> {
    let io = |source| SphericalError::Io { path: src.to_owned(), source };
    let bad = |what: String| SphericalError::Malformed { path: src.to_owned(), what };
    let mut file = std::fs::File::open(src).map_err(io)?;
    let len = file.metadata().map_err(io)?.len();
    // The top-level boxes: (type, start, end).
    let mut top = Vec::new();
    let mut at = 0u64;
    while at < len {
        let mut header = [0u8; 16];
        file.seek(SeekFrom::Start(at)).map_err(io)?;
        let n = Read::by_ref(&mut file).take(16).read(&mut header).map_err(io)?;
        if n < 8 {
            return Err(bad(format!("{} stray bytes at the end", len - at)));
        }
        let kind: [u8; 4] = header[4..8].try_into().expect("4 bytes");
        let size = match u32::from_be_bytes(header[..4].try_into().expect("4 bytes")) {
            0 => len - at,
            1 if n == 16 => u64::from_be_bytes(header[8..16].try_into().expect("8 bytes")),
            1 => return Err(bad("a truncated 64-bit box size".into())),
            s => u64::from(s),
        };
        if size < 8 || size > len - at {
            return Err(bad(format!(
                "top-level box '{}' of {size} bytes at byte {at} runs past the end ({len} bytes)",
                String::from_utf8_lossy(&kind)
            )));
        }
        top.push((kind, at, at + size));
        at += size;
    }
    let &(_, moov_start, moov_end) =
        top.iter().find(|(k, ..)| k == b"moov").ok_or_else(|| bad("no 'moov' box (is it an MP4 file?)".into()))?;
    // 64 MiB: far above any moov of a video cylstereo writes (≈ 20 bytes a frame), far below
    // what a corrupt size could make it allocate.
    const MAX_MOOV: u64 = 64 << 20;
    if moov_end - moov_start > MAX_MOOV {
        return Err(bad(format!("a 'moov' box of {} bytes (more than 64 MiB)", moov_end - moov_start)));
    }
    let mut moov = vec![0u8; (moov_end - moov_start) as usize];
    file.seek(SeekFrom::Start(moov_start)).map_err(io)?;
    file.read_exact(&mut moov).map_err(io)?;
    let boxes = spherical_boxes(layout);
    // Its new size is known once edited; chunk offsets past moov move by the growth.
    let (trial, video) = edit_moov(&moov, &boxes, u64::MAX, 0).map_err(bad)?;
    if video == 0 {
        return Err(bad("no video track with an H.264/H.265/VP9/AV1 sample entry".into()));
    }
    let shift = trial.len() as i64 - moov.len() as i64;
    let (new_moov, _) = edit_moov(&moov, &boxes, moov_end, shift).map_err(bad)?;
    let out_err = |source| SphericalError::Io { path: PathBuf::from("the output"), source };
    for (kind, start, end) in top {
        if &kind == b"moov" {
            out.write_all(&new_moov).map_err(out_err)?;
        } else {
            file.seek(SeekFrom::Start(start)).map_err(io)?;
            let copied = std::io::copy(&mut Read::by_ref(&mut file).take(end - start), out).map_err(out_err)?;
            if copied != end - start {
                return Err(bad(format!("the file ended early, at byte {}", start + copied)));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A minimal MP4: `ftyp`, then `moov` with one video and one audio track (each with one
    /// chunk offset) and `mdat`, in `order`.
    fn mp4(moov_first: bool) -> (Vec<u8>, u64) {
        let ftyp = make_box(b"ftyp", b"isom\0\0\0\0isom");
        let hdlr = |h: &[u8; 4]| make_full_box(b"hdlr", &[&[0u8; 4][..], h, &[0u8; 13]].concat());
        let entry = |k: &[u8; 4], extra: &[u8]| make_box(k, &[&[0u8; VISUAL_ENTRY_FIELDS][..], extra].concat());
        let stsd = |e: Vec<u8>| make_full_box(b"stsd", &[&1u32.to_be_bytes()[..], &e].concat());
        let stco = |o: u32| make_full_box(b"stco", &[&1u32.to_be_bytes()[..], &o.to_be_bytes()].concat());
        let trak = |h: &[u8; 4], e: Vec<u8>, o: u32| {
            let stbl = make_box(b"stbl", &[stsd(e), stco(o)].concat());
            let minf = make_box(b"minf", &stbl);
            let mdia = make_box(b"mdia", &[hdlr(h), minf].concat());
            make_box(b"trak", &mdia)
        };
        let mdat = make_box(b"mdat", b"videodataaudiodata");
        let build = |v: u32, a: u32| {
            let video = trak(b"vide", entry(b"avc1", &make_box(b"avcC", b"cfg")), v);
            let audio = trak(b"soun", make_box(b"mp4a", &[0u8; 28]), a);
            make_box(b"moov", &[make_box(b"mvhd", &[0u8; 100]), video, audio].concat())
        };
        let moov_len = build(0, 0).len() as u64;
        let lead = ftyp.len() as u64 + if moov_first { moov_len } else { 0 };
        let data = lead + 8; // mdat's payload
        let moov = build(data as u32, data as u32 + 9);
        let file = if moov_first { [ftyp, moov, mdat].concat() } else { [ftyp, mdat, moov].concat() };
        (file, data)
    }

    fn inject(file: &[u8], layout: SphericalLayout) -> Result<Vec<u8>, SphericalError> {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("in.mp4");
        std::fs::write(&path, file).unwrap();
        let mut out = Vec::new();
        inject_spherical(&path, &mut out, layout)?;
        Ok(out)
    }

    /// The payload offsets of the chunk offsets of the (video, audio) tracks, read back.
    fn offsets(file: &[u8]) -> Vec<u64> {
        let mut found = Vec::new();
        let mut i = 0;
        while let Some(p) = file[i..].windows(4).position(|w| w == b"stco") {
            let at = i + p + 4 + 8;
            found.push(u64::from(u32::from_be_bytes(file[at..at + 4].try_into().unwrap())));
            i += p + 4;
        }
        found
    }

    #[test]
    fn boxes_go_into_the_video_entry_only_after_its_codec_configuration() {
        for moov_first in [false, true] {
            let (file, _) = mp4(moov_first);
            let out = inject(&file, SphericalLayout::TopBottom).unwrap();
            let boxes = spherical_boxes(SphericalLayout::TopBottom);
            assert_eq!(out.len(), file.len() + boxes.len());
            let avcc = out.windows(4).position(|w| w == b"avcC").unwrap();
            let st3d = out.windows(4).position(|w| w == b"st3d").unwrap();
            assert_eq!(st3d, avcc + 3 + 4 + 4, "st3d follows avcC");
            assert_eq!(out.windows(4).filter(|w| w == b"sv3d").count(), 1, "only the video track");
            // The mdat payload is where the (shifted) offsets say.
            let data = out.windows(9).position(|w| w == b"videodata").unwrap() as u64;
            assert_eq!(offsets(&out), vec![data, data + 9]);
        }
    }

    #[test]
    fn injecting_twice_replaces_the_boxes() {
        let (file, _) = mp4(true);
        let once = inject(&file, SphericalLayout::TopBottom).unwrap();
        let twice = inject(&once, SphericalLayout::LeftRight).unwrap();
        assert_eq!(twice.len(), once.len());
        let st3d = twice.windows(4).position(|w| w == b"st3d").unwrap();
        assert_eq!(twice[st3d + 8], 2);
    }

    #[test]
    fn offsets_before_moov_stay_when_moov_is_last() {
        let (file, data) = mp4(false);
        let out = inject(&file, SphericalLayout::Mono).unwrap();
        assert_eq!(offsets(&out), vec![data, data + 9]);
        let moov = file.windows(4).position(|w| w == b"moov").unwrap() - 4;
        assert_eq!(out[..moov], file[..moov], "everything before moov is copied as it was");
    }

    #[test]
    fn malformed_files_are_errors_naming_the_file() {
        let (file, _) = mp4(false);
        for (what, bytes) in [
            ("not mp4", b"hello world, not a video at all".to_vec()),
            ("cut", file[..file.len() - 10].to_vec()),
            ("no moov", make_box(b"ftyp", b"isom")),
            ("no video", {
                let mut f = file.clone();
                let v = f.windows(4).position(|w| w == b"hdlr").unwrap() + 12;
                f[v..v + 4].copy_from_slice(b"text");
                f
            }),
        ] {
            let e = inject(&bytes, SphericalLayout::TopBottom).unwrap_err().to_string();
            assert!(e.contains("in.mp4") && e.contains("not a usable MP4"), "{what}: {e}");
        }
    }
}
