//! Bad input to the perception pipeline (issue 4, "Bad input"): wrong or unknown encodings,
//! data lengths that do not match the size, zero or enormous sizes, white and black frames,
//! covered markers. Each gives a clear result (an error that says what is wrong, or a scene
//! "no markers on image") and never a panic; seeded random loops (ChaCha8) stand in for
//! property tests.

use std::sync::OnceLock;

use image::{ExtendedColorType, ImageEncoder, codecs::png::PngEncoder};
use pickcell::cell::Cell;
use pickcell::config::schema::ReferenceDbSpec;
use pickcell::sim::light_table::{LightTableSim, SimParams};
use pickcell::vision::perceive::{
    ObjectClass, PerceiveError, PerceptionModel, PerceptionParams, Reason, Scene, SceneReport,
    perceive,
};
use pickcell::vision::reference::{ReferenceDb, cell_inputs, cell_stable_poses};
use pickcell::vision::render::Renderer;
use pickcell::vision::segment::{MAX_PIXELS, MIN_BACKLIGHT, Mono8Image, SegmentError};
use pickcell::vision::{PinholeCamera, TableView};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

// ---------------------------------------------------------------------------------------
// shared, built once per test binary

fn cell() -> &'static Cell {
    static CELL: OnceLock<Cell> = OnceLock::new();
    CELL.get_or_init(|| Cell::default_cell().expect("default cell"))
}

fn renderer() -> &'static Renderer {
    static R: OnceLock<Renderer> = OnceLock::new();
    R.get_or_init(|| Renderer::new(&PinholeCamera::from_spec(&cell().file.camera)))
}

/// A coarse database (120 mm, 30 deg: a few seconds to build instead of ~100 s): enough for
/// perception to run its whole path; identification is not what is tested here.
fn db() -> &'static ReferenceDb {
    static DB: OnceLock<ReferenceDb> = OnceLock::new();
    DB.get_or_init(|| {
        let cell = cell();
        let spec = ReferenceDbSpec {
            position_step_mm: 120.0,
            yaw_step_deg: 30.0,
            ..cell.file.reference_db.clone()
        };
        let poses = cell_stable_poses(cell).expect("stable poses");
        let inputs = cell_inputs(cell, renderer(), &poses);
        ReferenceDb::build(&inputs, &spec, |_, _| {}).expect("coarse reference db")
    })
}

fn params() -> &'static PerceptionParams {
    static P: OnceLock<PerceptionParams> = OnceLock::new();
    P.get_or_init(PerceptionParams::default)
}

fn model() -> PerceptionModel<'static> {
    PerceptionModel::new(cell(), db(), params())
}

fn camera_size() -> (u32, u32) {
    let c = &cell().file.camera;
    (c.width_px, c.height_px)
}

/// A realistic simulated frame whose four markers are all found (the first such of a few
/// seeds), and its scene.
fn realistic() -> &'static (Mono8Image, Scene) {
    static F: OnceLock<(Mono8Image, Scene)> = OnceLock::new();
    F.get_or_init(|| {
        let sim = LightTableSim::new(cell(), SimParams::default()).expect("simulator");
        let model = model();
        for index in 0..6 {
            let s = sim.image(41, index);
            let img = Mono8Image::new(s.width_px, s.height_px, s.pixels).unwrap();
            let scene = perceive(&img, &model).expect("a simulated frame perceives");
            if scene
                .markers
                .as_ref()
                .is_some_and(|m| m.centres_px.iter().all(Option::is_some))
            {
                eprintln!(
                    "realistic frame: seed 41 index {index}, {} objects, {} identified",
                    scene.objects.len(),
                    scene.identified().count()
                );
                return (img, scene);
            }
        }
        panic!("no simulated frame of seed 41 shows all four markers");
    })
}

/// The nominal projections of the four markers.
fn marker_pixels() -> [[f64; 2]; 4] {
    let cell = cell();
    let view = TableView::nominal(cell);
    cell.file.light_table.markers_mm.map(|m| {
        view.table_to_pixel([m[0] * 1e-3, m[1] * 1e-3, 0.0])
            .expect("markers are in view")
    })
}

/// Paints `[u0, u1) x [v0, v1)` (clipped to the image) with `grey`.
fn paint(img: &Mono8Image, rects: &[([i64; 4], u8)]) -> Mono8Image {
    let (w, h) = (img.width() as i64, img.height() as i64);
    let mut px = img.pixels().to_vec();
    for &([u0, v0, u1, v1], grey) in rects {
        for v in v0.max(0)..v1.min(h) {
            for u in u0.max(0)..u1.min(w) {
                px[(v * w + u) as usize] = grey;
            }
        }
    }
    Mono8Image::new(img.width(), img.height(), px).unwrap()
}

/// A ~60x60 px dark patch centred on marker `k`'s nominal projection (a hand, a rag).
fn cover(k: usize) -> ([i64; 4], u8) {
    let c = marker_pixels()[k];
    let (u, v) = (c[0].round() as i64, c[1].round() as i64);
    ([u - 30, v - 30, u + 30, v + 30], 30)
}

fn png(width: u32, height: u32, pixels: &[u8], colour: ExtendedColorType) -> Vec<u8> {
    let mut out = Vec::new();
    PngEncoder::new(&mut out)
        .write_image(pixels, width, height, colour)
        .expect("png encodes");
    out
}

/// `n` cases, times `PICKCELL_BAD_INPUT_SCALE` (default 1) for a longer hunt.
fn cases(n: usize) -> usize {
    let scale = std::env::var("PICKCELL_BAD_INPUT_SCALE")
        .ok()
        .and_then(|s| s.parse::<usize>().ok())
        .unwrap_or(1);
    n * scale.max(1)
}

fn random_bytes(rng: &mut ChaCha8Rng, n: usize) -> Vec<u8> {
    (0..n).map(|_| rng.random()).collect()
}

/// An error's message is non-empty and says which stage refused the frame.
fn check_message(e: &SegmentError) -> String {
    let msg = e.to_string();
    assert!(msg.starts_with("segment: ") && msg.len() > 12, "{msg:?}");
    msg
}

const PNG_SIGNATURE: [u8; 8] = [0x89, b'P', b'N', b'G', b'\r', b'\n', 0x1a, b'\n'];

// ---------------------------------------------------------------------------------------
// decode

#[test]
fn decode_never_panics_on_random_bytes() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for case in 0..cases(600) {
        let n = rng.random_range(0..4096);
        let mut bytes = random_bytes(&mut rng, n);
        // a third start with a PNG signature, a sixth with a PGM magic
        let prefix: &[u8] = match case % 6 {
            0 | 1 => &PNG_SIGNATURE,
            2 => b"P5\n",
            _ => &[],
        };
        bytes.splice(0..0, prefix.iter().copied());
        if let Err(e) = Mono8Image::decode(&bytes) {
            check_message(&e);
        }
    }
    // empty and tiny inputs
    for bytes in [
        &[][..],
        &[0],
        &PNG_SIGNATURE[..4],
        &PNG_SIGNATURE,
        b"P5",
        b"P5\n",
    ] {
        let e = Mono8Image::decode(bytes).expect_err("not an image");
        check_message(&e);
    }
}

#[test]
fn decode_of_truncated_and_corrupted_pngs_is_an_error_or_the_right_size() {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let (w, h) = (37, 23);
    let pixels = random_bytes(&mut rng, (w * h) as usize);
    let good = png(w, h, &pixels, ExtendedColorType::L8);
    let img = Mono8Image::decode(&good).expect("the intact PNG decodes");
    assert_eq!((img.width(), img.height()), (w, h));
    assert_eq!(img.pixels(), &pixels[..]);
    for case in 0..cases(500) {
        let mut bytes = good.clone();
        if case % 2 == 0 {
            bytes.truncate(rng.random_range(0..good.len()));
        }
        if case % 3 != 0 {
            for _ in 0..rng.random_range(1..8) {
                let i = rng.random_range(0..bytes.len().max(1));
                if let Some(b) = bytes.get_mut(i) {
                    *b ^= 1 << rng.random_range(0..8);
                }
            }
        }
        match Mono8Image::decode(&bytes) {
            // a flip in an ancillary chunk, or past the image data, may leave it readable
            Ok(img) => {
                assert_eq!(
                    img.pixels().len() as u64,
                    u64::from(img.width()) * u64::from(img.height())
                );
            }
            Err(e) => {
                check_message(&e);
            }
        }
    }
}

#[test]
fn decode_refuses_colour_and_16_bit_pngs_naming_the_colour_type() {
    let rgb = png(4, 3, &[100; 4 * 3 * 3], ExtendedColorType::Rgb8);
    let e = Mono8Image::decode(&rgb).unwrap_err();
    assert!(
        matches!(&e, SegmentError::Encoding { encoding } if encoding.contains("Rgb8")),
        "{e:?}"
    );
    assert!(check_message(&e).contains("Rgb8"));

    let grey16 = png(4, 3, &[7; 4 * 3 * 2], ExtendedColorType::L16);
    let e = Mono8Image::decode(&grey16).unwrap_err();
    assert!(
        matches!(&e, SegmentError::Encoding { encoding } if encoding.contains("L16")),
        "{e:?}"
    );
    assert!(check_message(&e).contains("L16"));

    let rgba = png(2, 2, &[1; 16], ExtendedColorType::Rgba8);
    assert!(matches!(
        Mono8Image::decode(&rgba),
        Err(SegmentError::Encoding { .. })
    ));
}

#[test]
fn decode_reads_pgm_and_refuses_enormous_and_unknown_headers() {
    // a P5 PGM: 4x3, pixels 0..12 scaled
    let pixels: Vec<u8> = (0..12).map(|i| i * 20).collect();
    let mut pgm = b"P5\n# a comment\n4 3\n255\n".to_vec();
    pgm.extend_from_slice(&pixels);
    let img = Mono8Image::decode(&pgm).expect("PGM decodes");
    assert_eq!((img.width(), img.height()), (4, 3));
    assert_eq!(img.pixels(), &pixels[..]);
    assert_eq!(img.get(3, 2), Some(220));

    // a PGM whose data is short
    let e = Mono8Image::decode(&pgm[..pgm.len() - 3]).unwrap_err();
    check_message(&e);

    // 100000 x 100000: 10 GB. Must be refused from the header, not allocated
    let mut huge = b"P5\n100000 100000\n255\n".to_vec();
    huge.extend_from_slice(&[0; 64]);
    let e = Mono8Image::decode(&huge).unwrap_err();
    assert_eq!(
        e,
        SegmentError::TooLarge {
            width: 100_000,
            height: 100_000,
            max: MAX_PIXELS
        }
    );
    assert!(check_message(&e).contains("100000x100000"));

    // a PNG header (IHDR with a correct CRC) claiming 60000 x 60000 grey
    let huge_png = png_header_only(60_000, 60_000);
    let e = Mono8Image::decode(&huge_png).unwrap_err();
    assert!(matches!(e, SegmentError::TooLarge { .. }), "{e:?}");
    let e = Mono8Image::decode(&png_header_only(100_000_001, 1)).unwrap_err();
    assert!(matches!(e, SegmentError::TooLarge { .. }), "{e:?}");
    // zero and absurd dimensions in the header: an error whichever layer sees it first
    for (w, h) in [(0, 5), (5, 0), (0, 0), (u32::MAX, u32::MAX), (1 << 31, 1)] {
        let e = Mono8Image::decode(&png_header_only(w, h)).unwrap_err();
        check_message(&e);
    }
    // a small header whose data does not decode
    let e = Mono8Image::decode(&png_header_only(8, 8)).unwrap_err();
    assert!(matches!(e, SegmentError::Decode(_)), "{e:?}");

    // a 16-bit PGM
    let mut pgm16 = b"P5\n2 2\n65535\n".to_vec();
    pgm16.extend_from_slice(&[0; 8]);
    let e = Mono8Image::decode(&pgm16).unwrap_err();
    assert!(matches!(e, SegmentError::Encoding { .. }), "{e:?}");

    // a colour PPM
    let mut ppm = b"P6\n2 2\n255\n".to_vec();
    ppm.extend_from_slice(&[9; 12]);
    let e = Mono8Image::decode(&ppm).unwrap_err();
    assert!(matches!(e, SegmentError::Encoding { .. }), "{e:?}");

    // a JPEG's start, a GIF's, and nothing known
    let jpeg = [
        0xFF, 0xD8, 0xFF, 0xE0, 0, 0x10, b'J', b'F', b'I', b'F', 0, 1, 1, 0,
    ];
    let e = Mono8Image::decode(&jpeg).unwrap_err();
    assert!(matches!(e, SegmentError::Decode(_)), "{e:?}");
    assert!(check_message(&e).contains("only PNG and PGM"), "{e}");
    let e = Mono8Image::decode(b"GIF89a\x01\x00\x01\x00\x00\x00\x00").unwrap_err();
    assert!(matches!(e, SegmentError::Decode(_)), "{e:?}");
    let e = Mono8Image::decode(b"hello, world: not an image at all").unwrap_err();
    assert!(check_message(&e).contains("neither PNG nor PGM"), "{e}");
}

#[test]
fn decode_never_panics_on_random_pnm_headers() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let numbers = [
        "0",
        "1",
        "2",
        "255",
        "256",
        "65535",
        "65536",
        "4294967295",
        "4294967296",
        "99999999999999999999",
        "-1",
        "x",
        "",
    ];
    let number = |rng: &mut ChaCha8Rng| -> String {
        if rng.random_bool(0.5) {
            numbers[rng.random_range(0..numbers.len())].to_owned()
        } else {
            rng.random_range(0..70_000u32).to_string()
        }
    };
    for _ in 0..cases(400) {
        let magic = rng.random_range(1..=7);
        let mut bytes = if magic == 7 {
            let tuple = [
                "GRAYSCALE",
                "GRAYSCALE_ALPHA",
                "RGB",
                "RGB_ALPHA",
                "BLACKANDWHITE",
                "?",
            ][rng.random_range(0..6)];
            format!(
                "P7\nWIDTH {}\nHEIGHT {}\nDEPTH {}\nMAXVAL {}\nTUPLTYPE {tuple}\nENDHDR\n",
                number(&mut rng),
                number(&mut rng),
                rng.random_range(0..6),
                number(&mut rng)
            )
        } else {
            format!(
                "P{magic}\n{} {}\n{}\n",
                number(&mut rng),
                number(&mut rng),
                number(&mut rng)
            )
        }
        .into_bytes();
        let n = rng.random_range(0..2048);
        if magic == 1 || magic == 2 || magic == 3 {
            // ASCII formats: digits and spaces, sometimes garbage
            bytes.extend((0..n).map(|_| {
                if rng.random_bool(0.9) {
                    b"0123456789 \n"[rng.random_range(0..12)]
                } else {
                    rng.random()
                }
            }));
        } else {
            bytes.extend(random_bytes(&mut rng, n));
        }
        match Mono8Image::decode(&bytes) {
            Ok(img) => assert_eq!(
                img.pixels().len() as u64,
                u64::from(img.width()) * u64::from(img.height())
            ),
            Err(e) => {
                check_message(&e);
            }
        }
    }
}

/// A PNG's signature and IHDR (8-bit grey) of the given size, a token IDAT and an IEND.
fn png_header_only(width: u32, height: u32) -> Vec<u8> {
    fn chunk(out: &mut Vec<u8>, kind: &[u8; 4], data: &[u8]) {
        out.extend_from_slice(&(data.len() as u32).to_be_bytes());
        let mut body = kind.to_vec();
        body.extend_from_slice(data);
        out.extend_from_slice(&body);
        out.extend_from_slice(&crc32(&body).to_be_bytes());
    }
    let mut ihdr = Vec::new();
    ihdr.extend_from_slice(&width.to_be_bytes());
    ihdr.extend_from_slice(&height.to_be_bytes());
    ihdr.extend_from_slice(&[8, 0, 0, 0, 0]);
    let mut out = PNG_SIGNATURE.to_vec();
    chunk(&mut out, b"IHDR", &ihdr);
    // a token of image data (the decoder reads up to the first IDAT for the header)
    chunk(
        &mut out,
        b"IDAT",
        &[0x78, 0x9c, 0x03, 0x00, 0x00, 0x00, 0x00, 0x01],
    );
    chunk(&mut out, b"IEND", &[]);
    out
}

fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = 0xFFFF_FFFFu32;
    for &b in bytes {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0xEDB8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

// ---------------------------------------------------------------------------------------
// new, from_slice, from_message

#[test]
fn new_and_from_slice_check_the_size() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let dims = [0u32, 1, 2, 7, 640, 65_536, 100_001, u32::MAX];
    for _ in 0..cases(400) {
        let w = if rng.random_bool(0.5) {
            dims[rng.random_range(0..dims.len())]
        } else {
            rng.random_range(0..64)
        };
        let h = if rng.random_bool(0.5) {
            dims[rng.random_range(0..dims.len())]
        } else {
            rng.random_range(0..64)
        };
        let n = u64::from(w) * u64::from(h);
        let len = match rng.random_range(0..3) {
            0 if n <= 8192 => n as usize,
            1 if n <= 8192 => (n as usize).saturating_sub(1),
            _ => rng.random_range(0..8192),
        };
        let data = random_bytes(&mut rng, len);
        let ok = w > 0 && h > 0 && n <= MAX_PIXELS && len as u64 == n;
        for r in [
            Mono8Image::from_slice(w, h, &data),
            Mono8Image::new(w, h, data.clone()),
        ] {
            match r {
                Ok(img) => {
                    assert!(ok, "{w}x{h} with {len} bytes accepted");
                    assert_eq!(img.pixels(), &data[..]);
                }
                Err(e) => {
                    assert!(!ok, "{w}x{h} with {len} bytes refused: {e}");
                    let msg = check_message(&e);
                    assert!(msg.contains(&format!("{w}x{h}")), "{msg}");
                    let expected = if w == 0 || h == 0 {
                        matches!(e, SegmentError::ZeroSize { .. })
                    } else if n > MAX_PIXELS {
                        matches!(e, SegmentError::TooLarge { .. })
                    } else {
                        matches!(e, SegmentError::LengthMismatch { got, .. } if got == len)
                    };
                    assert!(expected, "{w}x{h} {len}: {e:?}");
                }
            }
        }
    }
}

#[test]
fn from_message_accepts_only_consistent_mono8_messages() {
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let encodings = [
        "mono8",
        "8UC1",
        "rgb8",
        "bgr8",
        "mono16",
        "",
        "MONO8",
        "8UC3",
        "bayer_rggb8",
    ];
    let mut accepted = 0;
    for case in 0..cases(3000) {
        let encoding: String = if case % 5 == 4 {
            let n = rng.random_range(0..12);
            (0..n)
                .map(|_| char::from_u32(rng.random_range(0x20..0x250)).unwrap_or('?'))
                .collect()
        } else if rng.random_bool(0.5) {
            encodings[rng.random_range(0..2)].to_owned()
        } else {
            encodings[rng.random_range(0..encodings.len())].to_owned()
        };
        let pick = |rng: &mut ChaCha8Rng| match rng.random_range(0..10) {
            0 => 0,
            1 => u32::MAX,
            2 => rng.random(),
            _ => rng.random_range(1..48),
        };
        let (w, h) = (pick(&mut rng), pick(&mut rng));
        let step = match rng.random_range(0..5) {
            0 => w,
            1 => w.saturating_add(rng.random_range(1..9)),
            2 => w.saturating_sub(rng.random_range(1..4)),
            3 => rng.random(),
            _ => rng.random_range(0..64),
        };
        let exact = u64::from(h) * u64::from(step);
        let len = match rng.random_range(0..5) {
            0..=2 if exact <= 16_384 => exact as usize,
            3 if exact <= 16_384 => (exact as usize + rng.random_range(0..3)).saturating_sub(1),
            _ => rng.random_range(0..4096),
        };
        let data = random_bytes(&mut rng, len);
        let mono8 = encoding == "mono8" || encoding == "8UC1";
        let ok = mono8
            && w > 0
            && h > 0
            && step >= w
            && len as u64 == exact
            && u64::from(w) * u64::from(h) <= MAX_PIXELS;
        match Mono8Image::from_message(&encoding, w, h, step, &data) {
            Ok(img) => {
                assert!(ok, "{encoding:?} {w}x{h} step {step}, {len} bytes accepted");
                accepted += 1;
                assert_eq!((img.width(), img.height()), (w, h));
                // row v is the first w bytes of the v-th step of the message
                for v in 0..h {
                    let start = v as usize * step as usize;
                    assert_eq!(img.row(v), &data[start..start + w as usize]);
                }
            }
            Err(e) => {
                assert!(!ok, "{encoding:?} {w}x{h} step {step}, {len} bytes: {e}");
                let msg = check_message(&e);
                if !mono8 {
                    assert!(
                        matches!(&e, SegmentError::Encoding { encoding: got } if *got == encoding),
                        "{e:?}"
                    );
                    assert!(msg.contains(&format!("{encoding:?}")), "{msg}");
                } else if w == 0 || h == 0 {
                    assert!(matches!(e, SegmentError::ZeroSize { .. }), "{e:?}");
                    assert!(msg.contains(&format!("{w}x{h}")), "{msg}");
                } else {
                    assert!(
                        matches!(
                            e,
                            SegmentError::StepMismatch { .. } | SegmentError::TooLarge { .. }
                        ),
                        "{e:?}"
                    );
                    assert!(msg.contains(&format!("{w}x{h}")), "{msg}");
                    if let SegmentError::StepMismatch { got, expected, .. } = e {
                        assert_eq!((got, expected), (len, exact));
                        assert!(msg.contains(&format!("{step}-byte")), "{msg}");
                        assert!(msg.contains(&encoding), "{msg}");
                    }
                }
            }
        }
    }
    assert!(accepted > 100, "only {accepted} consistent messages drawn");
}

#[test]
fn from_message_unpads_rows_and_refuses_what_does_not_fit() {
    // 3x2, rows padded to 5 bytes with 0xEE
    let data = [1, 2, 3, 0xEE, 0xEE, 4, 5, 6, 0xEE, 0xEE];
    let img = Mono8Image::from_message("mono8", 3, 2, 5, &data).unwrap();
    assert_eq!(img.pixels(), &[1, 2, 3, 4, 5, 6]);
    let img = Mono8Image::from_message("8UC1", 3, 2, 3, &data[..6]).unwrap();
    assert_eq!(img.pixels(), &[1, 2, 3, 0xEE, 0xEE, 4]);
    // a step shorter than a row
    let e = Mono8Image::from_message("mono8", 3, 2, 2, &data[..4]).unwrap_err();
    assert!(
        matches!(e, SegmentError::StepMismatch { step: 2, .. }),
        "{e:?}"
    );
    // data one byte short, one long
    for n in [9, 11] {
        let bytes = vec![0; n];
        let e = Mono8Image::from_message("mono8", 3, 2, 5, &bytes).unwrap_err();
        assert!(
            matches!(e, SegmentError::StepMismatch { expected: 10, got, .. } if got == n),
            "{e:?}"
        );
        assert!(e.to_string().contains(&format!("got {n}")), "{e}");
    }
    // the colour encodings are named
    for enc in ["rgb8", "bgr8", "mono16", ""] {
        let e = Mono8Image::from_message(enc, 2, 1, 2, &[0, 0]).unwrap_err();
        assert_eq!(
            e,
            SegmentError::Encoding {
                encoding: enc.to_owned()
            }
        );
        assert!(e.to_string().contains(&format!("{enc:?}")), "{e}");
    }
    // zero and enormous sizes
    assert!(matches!(
        Mono8Image::from_message("mono8", 0, 5, 0, &[]),
        Err(SegmentError::ZeroSize { .. })
    ));
    assert!(matches!(
        Mono8Image::from_message("mono8", u32::MAX, u32::MAX, u32::MAX, &[0; 16]),
        Err(SegmentError::StepMismatch { .. })
    ));
    // over the pixel bound: refused as too large before the length is looked at (a
    // consistent message that large would be 200 MB, too much to build in a test)
    assert!(matches!(
        Mono8Image::from_slice(20_000, 10_000, &[]),
        Err(SegmentError::TooLarge { .. })
    ));
}

// ---------------------------------------------------------------------------------------
// perceive

#[test]
fn a_white_frame_is_a_scene_without_markers() {
    let (w, h) = camera_size();
    let img = Mono8Image::new(w, h, vec![255; (w * h) as usize]).unwrap();
    let scene = perceive(&img, &model()).expect("a white frame is a scene");
    assert!(scene.markers.is_none());
    let why = scene.markers_error.as_deref().expect("says why");
    assert!(why.contains("no markers"), "{why}");
    assert!(scene.objects.is_empty(), "{:?}", scene.objects.len());
    report_serialises(&scene);
}

#[test]
fn uniform_frames_are_a_scene_without_markers_or_no_backlight() {
    let (w, h) = camera_size();
    let model = model();
    let mut levels: Vec<u8> = (0..=255).step_by(5).collect();
    levels.extend([63, 64, 254]);
    let mut px = vec![0u8; (w * h) as usize];
    for level in levels {
        px.fill(level);
        let img = Mono8Image::from_slice(w, h, &px).unwrap();
        match perceive(&img, &model) {
            Ok(scene) => {
                assert!(level >= MIN_BACKLIGHT, "level {level}");
                assert_eq!(scene.threshold.backlight, level);
                assert!(scene.markers.is_none() && scene.objects.is_empty());
                let why = scene.markers_error.unwrap();
                assert!(why.contains("no markers on image"), "{why}");
            }
            Err(e) => {
                assert!(level < MIN_BACKLIGHT, "level {level}: {e}");
                assert_eq!(
                    e,
                    PerceiveError::Segment(SegmentError::NoBacklight {
                        level,
                        min: MIN_BACKLIGHT
                    })
                );
            }
        }
    }
}

#[test]
fn a_black_frame_has_no_backlight() {
    let (w, h) = camera_size();
    let img = Mono8Image::new(w, h, vec![0; (w * h) as usize]).unwrap();
    let e = perceive(&img, &model()).unwrap_err();
    assert!(
        matches!(
            e,
            PerceiveError::Segment(SegmentError::NoBacklight { level: 0, .. })
        ),
        "{e:?}"
    );
    assert!(e.to_string().contains("no backlight"), "{e}");
    // dim (lamp off, some stray light) is the same
    let img = Mono8Image::new(w, h, vec![40; (w * h) as usize]).unwrap();
    assert!(matches!(
        perceive(&img, &model()),
        Err(PerceiveError::Segment(SegmentError::NoBacklight { .. }))
    ));
}

#[test]
fn a_frame_of_another_size_is_refused() {
    let (w, h) = camera_size();
    for (fw, fh) in [(w / 2, h / 2), (h, w), (w + 1, h), (1, 1), (w, h - 1)] {
        let img = Mono8Image::new(fw, fh, vec![230; (fw * fh) as usize]).unwrap();
        let e = perceive(&img, &model()).unwrap_err();
        assert_eq!(
            e,
            PerceiveError::SizeMismatch {
                image: (fw, fh),
                camera: (w, h)
            }
        );
        assert!(e.to_string().contains(&format!("({fw}, {fh})")), "{e}");
    }
}

#[test]
fn random_frames_never_panic() {
    let (w, h) = camera_size();
    let n = (w * h) as usize;
    let model = model();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut px = vec![0u8; n];
    for case in 0..cases(36) {
        match case % 3 {
            // uniform random bytes
            0 => rng.fill(&mut px[..]),
            // a bright frame with dark specks
            1 => px.iter_mut().for_each(|p| {
                *p = if rng.random_bool(0.03) {
                    rng.random_range(0..60)
                } else {
                    235
                }
            }),
            // bright with random bytes in a band of rows
            _ => {
                px.fill(240);
                let v0 = rng.random_range(0..h as usize);
                let v1 = (v0 + rng.random_range(1..300)).min(h as usize);
                rng.fill(&mut px[v0 * w as usize..v1 * w as usize]);
            }
        }
        let img = Mono8Image::from_slice(w, h, &px).unwrap();
        match perceive(&img, &model) {
            Ok(scene) => {
                assert_eq!((scene.width_px, scene.height_px), (w, h));
                assert_eq!(scene.markers.is_none(), scene.markers_error.is_some());
                check_scene(&scene);
                report_serialises(&scene);
            }
            Err(e) => assert!(!e.to_string().is_empty()),
        }
    }
}

#[test]
fn two_covered_markers_make_every_object_an_obstacle_with_no_markers() {
    let (img, scene) = realistic();
    assert!(!scene.objects.is_empty());
    report_serialises(scene);
    let covered = paint(img, &[cover(0), cover(2)]);
    let scene = perceive(&covered, &model()).expect("a scene");
    assert!(scene.markers.is_none());
    let why = scene.markers_error.as_deref().unwrap();
    assert!(
        why.contains("marker 0") && why.contains("marker 2"),
        "{why}"
    );
    assert!(!scene.objects.is_empty());
    for o in &scene.objects {
        assert!(matches!(o.class, ObjectClass::Obstacle { .. }), "{o:?}");
        assert_eq!(o.reason, Some(Reason::NoMarkers));
    }
    check_scene(&scene);
    report_serialises(&scene);

    // all four covered: "no markers on image"
    let all = paint(img, &[cover(0), cover(1), cover(2), cover(3)]);
    let scene = perceive(&all, &model()).expect("a scene");
    assert!(scene.markers.is_none());
    assert!(
        scene
            .markers_error
            .as_deref()
            .unwrap()
            .contains("no markers on image"),
        "{:?}",
        scene.markers_error
    );
    assert!(
        scene
            .objects
            .iter()
            .all(|o| o.reason == Some(Reason::NoMarkers))
    );
    report_serialises(&scene);
}

#[test]
fn one_covered_marker_leaves_three_that_fix_the_pose() {
    let (img, _) = realistic();
    for k in [1, 3] {
        let covered = paint(img, &[cover(k)]);
        let scene = perceive(&covered, &model()).expect("a scene");
        let m = scene
            .markers
            .as_ref()
            .unwrap_or_else(|| panic!("three markers fix the pose: {:?}", scene.markers_error));
        assert!(scene.markers_error.is_none());
        for (i, c) in m.centres_px.iter().enumerate() {
            assert_eq!(c.is_none(), i == k, "marker {i}: {c:?}");
        }
        assert!(m.rms_px.is_finite());
        check_scene(&scene);
        report_serialises(&scene);
    }
}

#[test]
fn random_rectangles_on_a_realistic_frame_never_panic() {
    let (img, _) = realistic();
    let (w, h) = (i64::from(img.width()), i64::from(img.height()));
    let model = model();
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    for _ in 0..cases(20) {
        let rects: Vec<([i64; 4], u8)> = (0..rng.random_range(1..6))
            .map(|_| {
                let (u, v) = (rng.random_range(-100..w), rng.random_range(-100..h));
                let (du, dv) = (rng.random_range(1..400), rng.random_range(1..400));
                ([u, v, u + du, v + dv], rng.random())
            })
            .collect();
        let frame = paint(img, &rects);
        match perceive(&frame, &model) {
            Ok(scene) => {
                check_scene(&scene);
                report_serialises(&scene);
            }
            Err(e) => assert!(!e.to_string().is_empty()),
        }
    }
}

/// Every identified object has a finite pose, every obstacle a finite outline, and the
/// reason is set exactly for obstacles.
fn check_scene(scene: &Scene) {
    for o in &scene.objects {
        assert!(o.centroid_px.iter().all(|c| c.is_finite()), "{o:?}");
        match &o.class {
            ObjectClass::Identified { t_base_part, .. } => {
                assert!(o.reason.is_none());
                let t = t_base_part.to_homogeneous();
                assert!(t.iter().all(|x| x.is_finite()), "{t_base_part:?}");
            }
            ObjectClass::Obstacle {
                outline_table_m,
                height_m,
            } => {
                assert!(o.reason.is_some());
                assert!(height_m.is_finite());
                assert!(
                    outline_table_m.iter().flatten().all(|x| x.is_finite()),
                    "{outline_table_m:?}"
                );
            }
        }
    }
}

/// The JSON report writes (serde_json turns NaN into null rather than failing, but check
/// that nothing in the report errors) and reads back with the same shape.
fn report_serialises(scene: &Scene) {
    let report = SceneReport::new(scene, &cell().t_base_table);
    let json = serde_json::to_string(&report).expect("the report serialises");
    let v: serde_json::Value = serde_json::from_str(&json).expect("and parses");
    assert_eq!(
        v["objects"].as_array().map(Vec::len),
        Some(scene.objects.len())
    );
    assert_eq!(v["markers"].is_null(), scene.markers.is_none());
    assert_eq!(v["markers_error"].is_null(), scene.markers_error.is_none());
}

#[test]
fn json_reports_of_bad_scenes_serialise() {
    let (w, h) = camera_size();
    // white, covered markers (via the realistic frame), and a frame of specks
    let white = Mono8Image::new(w, h, vec![255; (w * h) as usize]).unwrap();
    let scene = perceive(&white, &model()).unwrap();
    let json = serde_json::to_string(&SceneReport::new(&scene, &cell().t_base_table)).unwrap();
    assert!(json.contains("\"markers\":null"), "{json}");
    assert!(json.contains("no markers on image"), "{json}");
    let (img, _) = realistic();
    let scene = perceive(&paint(img, &[cover(0), cover(1)]), &model()).unwrap();
    let json = serde_json::to_string(&SceneReport::new(&scene, &cell().t_base_table)).unwrap();
    assert!(json.contains("\"no_markers\""), "{json}");
}

/// A frame's grey level at `(u, v)`.
type Pattern = Box<dyn Fn(usize, usize) -> u8>;

#[test]
fn pathological_patterns_never_panic() {
    let (w, h) = camera_size();
    let (wu, hu) = (w as usize, h as usize);
    let model = model();
    let patterns: Vec<(&str, Pattern)> = vec![
        (
            "checkerboard",
            Box::new(|u, v| if (u + v) % 2 == 0 { 20 } else { 230 }),
        ),
        (
            "isolated specks",
            Box::new(|u, v| if u % 2 == 0 && v % 2 == 0 { 20 } else { 230 }),
        ),
        (
            "one-pixel columns",
            Box::new(|u, _| if u % 2 == 0 { 20 } else { 230 }),
        ),
        (
            "one-pixel rows",
            Box::new(|_, v| if v % 3 == 0 { 20 } else { 230 }),
        ),
        (
            "horizontal ramp",
            Box::new(move |u, _| (u * 255 / wu) as u8),
        ),
        ("vertical ramp", Box::new(move |_, v| (v * 255 / hu) as u8)),
        (
            "dark disc over the middle",
            Box::new(move |u, v| {
                let (du, dv) = (u as f64 - wu as f64 / 2.0, v as f64 - hu as f64 / 2.0);
                if du.hypot(dv) < 700.0 { 15 } else { 235 }
            }),
        ),
        (
            "dark border",
            Box::new(move |u, v| {
                if u < 3 || v < 3 || u + 3 >= wu || v + 3 >= hu {
                    0
                } else {
                    240
                }
            }),
        ),
        (
            "two levels only",
            Box::new(|u, v| if (u / 64 + v / 64) % 2 == 0 { 100 } else { 101 }),
        ),
    ];
    for (name, f) in patterns {
        let px: Vec<u8> = (0..hu)
            .flat_map(|v| (0..wu).map(move |u| (u, v)))
            .map(|(u, v)| f(u, v))
            .collect();
        let img = Mono8Image::new(w, h, px).unwrap();
        let t = std::time::Instant::now();
        let r = perceive(&img, &model);
        eprintln!(
            "{name}: {:?} in {:.2} s",
            r.as_ref()
                .map(|s| (s.objects.len(), s.markers_error.clone())),
            t.elapsed().as_secs_f64()
        );
        match r {
            Ok(scene) => {
                check_scene(&scene);
                report_serialises(&scene);
            }
            Err(e) => assert!(!e.to_string().is_empty()),
        }
    }
}
