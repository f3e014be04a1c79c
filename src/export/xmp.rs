//! XMP metadata in JPEG files: Google's Photo Sphere properties (`GPano`), Cardboard Camera's
//! second image (`GImage`), and the APP1 segments that carry them.
//!
//! Format facts (Adobe XMP Specification Part 3, §1.1.3; Google's Photo Sphere XMP and
//! Cardboard Camera VR photo formats):
//!
//! - **Standard XMP**: one APP1 segment (`FF E1`, then a 2-byte big-endian length that counts
//!   itself), holding the 29-byte signature `http://ns.adobe.com/xap/1.0/\0` and the packet. A
//!   segment's length field is at most 65 535, so the packet is at most 65 504 bytes.
//! - **Extended XMP**: properties too large for that (Cardboard's base64 right eye) go into a
//!   second packet, split into chunks of at most [`EXTENDED_CHUNK_MAX`] bytes, one per APP1
//!   segment: the 35-byte signature `http://ns.adobe.com/xmp/extension/\0`, the GUID (32
//!   upper-case hex digits: the MD5 of the whole extended packet), the packet's full length and
//!   this chunk's offset in it (both u32 big-endian), then the chunk. The standard packet names
//!   the GUID in `xmpNote:HasExtendedXMP`.
//! - **GPano** (`http://ns.google.com/photos/1.0/panorama/`): `ProjectionType=equirectangular`,
//!   `UsePanoramaViewer`, the full panorama's size and the image's crop of it, in pixels, and
//!   `PoseHeadingDegrees`, the compass heading of the image centre in degrees, `[0, 360)`.
//! - **GImage** (`http://ns.google.com/photos/1.0/image/`): Cardboard Camera's right eye,
//!   `GImage:Mime` (`image/jpeg`, in the standard packet) and `GImage:Data` (the JPEG in base64,
//!   in the extended packet); the primary image of the file is the left eye.

use base64::Engine;
use md5::{Digest, Md5};
use xmp_writer::{CustomNamespace, Namespace, XmpWriter};

/// The standard XMP segment's signature (with its NUL).
pub const XMP_SIGNATURE: &[u8] = b"http://ns.adobe.com/xap/1.0/\0";
/// The extended XMP segments' signature (with its NUL).
pub const EXTENDED_SIGNATURE: &[u8] = b"http://ns.adobe.com/xmp/extension/\0";
/// Largest APP segment payload: the length field (at most 65 535) counts its own 2 bytes.
pub const SEGMENT_PAYLOAD_MAX: usize = 65_533;
/// Largest extended-XMP chunk: a segment's payload less the signature, GUID, length and offset.
pub const EXTENDED_CHUNK_MAX: usize = SEGMENT_PAYLOAD_MAX - 35 - 32 - 4 - 4;

/// Why XMP could not be added to a JPEG.
#[derive(Debug, thiserror::Error)]
pub enum XmpError {
    /// The bytes do not start with a JPEG SOI marker (`FF D8`).
    #[error("not a JPEG stream (no SOI marker)")]
    NotJpeg,
    /// The JPEG's header segments are cut short.
    #[error("truncated JPEG header at byte {0}")]
    Truncated(usize),
    /// The standard packet does not fit one APP1 segment.
    #[error("the standard XMP packet is {0} bytes, over one APP1 segment's {SEGMENT_PAYLOAD_MAX}")]
    TooLarge(usize),
    /// The extended packet is over the 4 GiB its u32 length field can say.
    #[error("the extended XMP packet is {0} bytes, over 4 GiB")]
    ExtendedTooLarge(usize),
}

/// Photo Sphere properties of an equirectangular image, in pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhotoSphere {
    /// Width of the full 360° panorama the image is (a crop of).
    pub full_width: u32,
    /// Height of the full 180° panorama.
    pub full_height: u32,
    /// The image's left column in the full panorama.
    pub cropped_left: u32,
    /// The image's top row in the full panorama.
    pub cropped_top: u32,
    /// The image's width.
    pub cropped_width: u32,
    /// The image's height.
    pub cropped_height: u32,
    /// Compass heading of the image centre, degrees in `[0, 360)`.
    pub pose_heading_deg: f64,
    /// Whether viewers should show the image in a panorama viewer (`True`) or flat (`False`).
    pub use_panorama_viewer: bool,
}

impl PhotoSphere {
    /// A whole equirectangular panorama of `width`×`height` pixels (no crop). Our inputs carry
    /// no compass heading, so the heading is 0: viewers open facing the image centre, the
    /// input's forward direction.
    pub fn full(width: u32, height: u32) -> Self {
        Self {
            full_width: width,
            full_height: height,
            cropped_left: 0,
            cropped_top: 0,
            cropped_width: width,
            cropped_height: height,
            pose_heading_deg: 0.0,
            use_panorama_viewer: true,
        }
    }
}

fn gpano() -> Namespace<'static> {
    Namespace::Custom(Box::new(CustomNamespace::new(
        "Google Photo Sphere",
        "GPano",
        "http://ns.google.com/photos/1.0/panorama/",
    )))
}

fn gimage() -> Namespace<'static> {
    Namespace::Custom(Box::new(CustomNamespace::new(
        "Google Image",
        "GImage",
        "http://ns.google.com/photos/1.0/image/",
    )))
}

fn xmp_note() -> Namespace<'static> {
    Namespace::Custom(Box::new(CustomNamespace::new("XMP Note", "xmpNote", "http://ns.adobe.com/xmp/note/")))
}

fn write_gpano(w: &mut XmpWriter<'_>, p: &PhotoSphere) {
    w.element("ProjectionType", gpano()).value("equirectangular");
    w.element("UsePanoramaViewer", gpano()).value(p.use_panorama_viewer);
    w.element("FullPanoWidthPixels", gpano()).value(i64::from(p.full_width));
    w.element("FullPanoHeightPixels", gpano()).value(i64::from(p.full_height));
    w.element("CroppedAreaLeftPixels", gpano()).value(i64::from(p.cropped_left));
    w.element("CroppedAreaTopPixels", gpano()).value(i64::from(p.cropped_top));
    w.element("CroppedAreaImageWidthPixels", gpano()).value(i64::from(p.cropped_width));
    w.element("CroppedAreaImageHeightPixels", gpano()).value(i64::from(p.cropped_height));
    w.element("PoseHeadingDegrees", gpano()).value(p.pose_heading_deg.rem_euclid(360.0));
    w.element("StitchingSoftware", gpano()).value("cylstereo");
}

fn segment(signature: &[u8], body: &[u8]) -> Result<Vec<u8>, XmpError> {
    let payload = [signature, body].concat();
    if payload.len() > SEGMENT_PAYLOAD_MAX {
        return Err(XmpError::TooLarge(payload.len() - signature.len()));
    }
    Ok(payload)
}

/// The APP1 payload (signature and packet) of a Photo Sphere's standard XMP.
pub fn photo_sphere_segment(p: &PhotoSphere) -> Result<Vec<u8>, XmpError> {
    let mut w = XmpWriter::new();
    write_gpano(&mut w, p);
    segment(XMP_SIGNATURE, w.finish(None).as_bytes())
}

/// The APP1 payloads of a Cardboard Camera VR photo: the standard XMP (GPano of the left eye,
/// `GImage:Mime`, `xmpNote:HasExtendedXMP`), then the extended XMP (`GImage:Data`, the right eye
/// `right_jpeg` in base64) in as many chunks as it takes.
pub fn cardboard_segments(p: &PhotoSphere, right_jpeg: &[u8]) -> Result<Vec<Vec<u8>>, XmpError> {
    let data = base64::engine::general_purpose::STANDARD.encode(right_jpeg);
    let mut ext = XmpWriter::new();
    ext.element("Data", gimage()).value(data.as_str());
    // The extended packet is the x:xmpmeta element alone, without the xpacket wrapper.
    let extended = strip_xpacket(&ext.finish(None));
    let len = u32::try_from(extended.len()).map_err(|_| XmpError::ExtendedTooLarge(extended.len()))?;
    let guid: String = Md5::digest(extended.as_bytes()).iter().map(|b| format!("{b:02X}")).collect();

    let mut std = XmpWriter::new();
    write_gpano(&mut std, p);
    std.element("Mime", gimage()).value("image/jpeg");
    std.element("HasExtendedXMP", xmp_note()).value(guid.as_str());
    let mut segments = vec![segment(XMP_SIGNATURE, std.finish(None).as_bytes())?];
    for (i, chunk) in extended.as_bytes().chunks(EXTENDED_CHUNK_MAX).enumerate() {
        let mut body = Vec::with_capacity(32 + 8 + chunk.len());
        body.extend_from_slice(guid.as_bytes());
        body.extend_from_slice(&len.to_be_bytes());
        body.extend_from_slice(&((i * EXTENDED_CHUNK_MAX) as u32).to_be_bytes());
        body.extend_from_slice(chunk);
        segments.push(segment(EXTENDED_SIGNATURE, &body)?);
    }
    Ok(segments)
}

fn strip_xpacket(packet: &str) -> String {
    let start = packet.find("<x:xmpmeta").unwrap_or(0);
    let end = packet.rfind("</x:xmpmeta>").map_or(packet.len(), |i| i + "</x:xmpmeta>".len());
    packet[start..end].to_owned()
}

/// `jpeg` with APP1 segments holding `payloads` inserted after SOI and any JFIF APP0 segment
/// (where readers look for XMP), in order.
pub fn insert_app1(jpeg: &[u8], payloads: &[Vec<u8>]) -> Result<Vec<u8>, XmpError> {
    if jpeg.len() < 4 || jpeg[..2] != [0xFF, 0xD8] {
        return Err(XmpError::NotJpeg);
    }
    let mut at = 2;
    if jpeg[2..4] == [0xFF, 0xE0] {
        let len = jpeg.get(4..6).ok_or(XmpError::Truncated(4))?;
        at = 4 + usize::from(u16::from_be_bytes([len[0], len[1]]));
        if at > jpeg.len() {
            return Err(XmpError::Truncated(jpeg.len()));
        }
    }
    let extra: usize = payloads.iter().map(|p| p.len() + 4).sum();
    let mut out = Vec::with_capacity(jpeg.len() + extra);
    out.extend_from_slice(&jpeg[..at]);
    for p in payloads {
        if p.len() > SEGMENT_PAYLOAD_MAX {
            return Err(XmpError::TooLarge(p.len()));
        }
        out.extend_from_slice(&[0xFF, 0xE1]);
        out.extend_from_slice(&((p.len() + 2) as u16).to_be_bytes());
        out.extend_from_slice(p);
    }
    out.extend_from_slice(&jpeg[at..]);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small_jpeg(w: u32, h: u32) -> Vec<u8> {
        let img =
            image::RgbImage::from_fn(w, h, |x, y| image::Rgb([(x * 7) as u8, (y * 5) as u8, ((x ^ y) * 3) as u8]));
        let mut buf = std::io::Cursor::new(Vec::new());
        image::codecs::jpeg::JpegEncoder::new_with_quality(&mut buf, 90).encode_image(&img).unwrap();
        buf.into_inner()
    }

    /// The APP1 payloads of `jpeg`, in order.
    fn app1_segments(jpeg: &[u8]) -> Vec<Vec<u8>> {
        let (mut at, mut out) = (2, Vec::new());
        while jpeg[at] == 0xFF && jpeg[at + 1] != 0xDA {
            let len = usize::from(u16::from_be_bytes([jpeg[at + 2], jpeg[at + 3]]));
            if jpeg[at + 1] == 0xE1 {
                out.push(jpeg[at + 4..at + 2 + len].to_vec());
            }
            at += 2 + len;
        }
        out
    }

    #[test]
    fn photo_sphere_packet_names_every_required_property() {
        let seg = photo_sphere_segment(&PhotoSphere::full(4096, 2048)).unwrap();
        assert!(seg.starts_with(XMP_SIGNATURE));
        let xml = std::str::from_utf8(&seg[XMP_SIGNATURE.len()..]).unwrap();
        for tag in [
            "<GPano:ProjectionType>equirectangular</GPano:ProjectionType>",
            "<GPano:UsePanoramaViewer>True</GPano:UsePanoramaViewer>",
            "<GPano:FullPanoWidthPixels>4096</GPano:FullPanoWidthPixels>",
            "<GPano:FullPanoHeightPixels>2048</GPano:FullPanoHeightPixels>",
            "<GPano:CroppedAreaImageWidthPixels>4096</GPano:CroppedAreaImageWidthPixels>",
            "<GPano:CroppedAreaTopPixels>0</GPano:CroppedAreaTopPixels>",
            "<GPano:PoseHeadingDegrees>0</GPano:PoseHeadingDegrees>",
            "xmlns:GPano=\"http://ns.google.com/photos/1.0/panorama/\"",
        ] {
            assert!(xml.contains(tag), "{tag} missing from {xml}");
        }
    }

    #[test]
    fn inserted_segments_keep_the_jpeg_decodable() {
        let jpeg = small_jpeg(40, 20);
        let seg = photo_sphere_segment(&PhotoSphere::full(40, 20)).unwrap();
        let out = insert_app1(&jpeg, std::slice::from_ref(&seg)).unwrap();
        assert_eq!(app1_segments(&out), vec![seg]);
        let a = image::load_from_memory(&jpeg).unwrap().to_rgb8();
        let b = image::load_from_memory(&out).unwrap().to_rgb8();
        assert_eq!(a, b);
        assert!(matches!(insert_app1(b"\x89PNG....", &[]), Err(XmpError::NotJpeg)));
        assert!(matches!(insert_app1(&[0xFF, 0xD8, 0xFF, 0xE0, 0x40], &[]), Err(XmpError::Truncated(_))));
    }

    /// A right eye of 300 kB needs several extended chunks; put back together by offset they
    /// are one packet whose MD5 is the GUID, and its base64 is the right eye's bytes.
    #[test]
    fn extended_xmp_chunks_reassemble_to_the_right_eye() {
        let right: Vec<u8> = (0..300_000u32).map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8).collect();
        let segs = cardboard_segments(&PhotoSphere::full(64, 32), &right).unwrap();
        assert!(segs.len() >= 7, "{} segments", segs.len());
        let std_xml = std::str::from_utf8(&segs[0][XMP_SIGNATURE.len()..]).unwrap();
        assert!(std_xml.contains("<GImage:Mime>image/jpeg</GImage:Mime>"), "{std_xml}");
        let guid = std_xml.split("<xmpNote:HasExtendedXMP>").nth(1).unwrap()[..32].to_owned();
        let mut packet = Vec::new();
        for s in &segs[1..] {
            assert!(s.len() <= SEGMENT_PAYLOAD_MAX);
            assert!(s.starts_with(EXTENDED_SIGNATURE));
            let body = &s[EXTENDED_SIGNATURE.len()..];
            assert_eq!(std::str::from_utf8(&body[..32]).unwrap(), guid);
            let full = u32::from_be_bytes(body[32..36].try_into().unwrap()) as usize;
            let offset = u32::from_be_bytes(body[36..40].try_into().unwrap()) as usize;
            assert_eq!(offset, packet.len());
            packet.extend_from_slice(&body[40..]);
            assert!(packet.len() <= full);
        }
        let digest: String = Md5::digest(&packet).iter().map(|b| format!("{b:02X}")).collect();
        assert_eq!(digest, guid);
        let xml = String::from_utf8(packet).unwrap();
        let b64 = xml.split("<GImage:Data>").nth(1).unwrap().split('<').next().unwrap();
        assert_eq!(base64::engine::general_purpose::STANDARD.decode(b64).unwrap(), right);
    }
}
