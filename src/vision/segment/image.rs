//! An 8-bit single-channel frame whose size has been checked once, so everything downstream
//! can index it without bounds worries.

use super::SegmentError;

/// Frames larger than this (100 MP) are refused: the camera gives 5 MP, and a bound keeps a
/// corrupt header from making us allocate or loop over gigabytes.
pub const MAX_PIXELS: u64 = 100_000_000;

/// A row-major mono8 image, `pixels.len() == width * height`, both dimensions non-zero.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Mono8Image {
    width: u32,
    height: u32,
    pixels: Vec<u8>,
}

impl Mono8Image {
    /// Takes ownership of raw bytes after checking their size (the bytes come from outside:
    /// a camera driver or a file, so a wrong length is an error, not a panic).
    pub fn new(width: u32, height: u32, pixels: Vec<u8>) -> Result<Mono8Image, SegmentError> {
        check_size(width, height, pixels.len())?;
        Ok(Mono8Image {
            width,
            height,
            pixels,
        })
    }

    /// [`Self::new`] on a copy of borrowed bytes (checked before copying).
    pub fn from_slice(width: u32, height: u32, pixels: &[u8]) -> Result<Mono8Image, SegmentError> {
        check_size(width, height, pixels.len())?;
        Ok(Mono8Image {
            width,
            height,
            pixels: pixels.to_vec(),
        })
    }

    /// The pixels of an image message (sensor_msgs/Image): `encoding` must be `mono8` (or
    /// its OpenCV name `8UC1`), `step` at least `width`, and `data` exactly `height * step`
    /// bytes (rows padded to `step` are unpadded here).
    pub fn from_message(
        encoding: &str,
        width: u32,
        height: u32,
        step: u32,
        data: &[u8],
    ) -> Result<Mono8Image, SegmentError> {
        if !matches!(encoding, "mono8" | "8UC1") {
            return Err(SegmentError::Encoding {
                encoding: encoding.to_owned(),
            });
        }
        if width == 0 || height == 0 {
            return Err(SegmentError::ZeroSize { width, height });
        }
        let expected = u64::from(height) * u64::from(step);
        if step < width || expected != data.len() as u64 {
            return Err(SegmentError::StepMismatch {
                encoding: encoding.to_owned(),
                width,
                height,
                step,
                expected,
                got: data.len(),
            });
        }
        if step == width {
            return Mono8Image::from_slice(width, height, data);
        }
        check_size(width, height, width as usize * height as usize)?;
        let mut pixels = Vec::with_capacity(width as usize * height as usize);
        for row in data.chunks_exact(step as usize) {
            pixels.extend_from_slice(&row[..width as usize]);
        }
        Mono8Image::new(width, height, pixels)
    }

    /// Decodes a PNG or PGM file's bytes, which must hold an 8-bit greyscale image (a colour
    /// or 16-bit image is refused with its colour type named, not converted: a camera
    /// configured wrongly should be noticed). The header is checked against [`MAX_PIXELS`]
    /// before any pixel is decoded.
    pub fn decode(bytes: &[u8]) -> Result<Mono8Image, SegmentError> {
        let reader = image::ImageReader::new(std::io::Cursor::new(bytes))
            .with_guessed_format()
            .map_err(|e| SegmentError::Decode(e.to_string()))?;
        if !matches!(
            reader.format(),
            Some(image::ImageFormat::Png | image::ImageFormat::Pnm)
        ) {
            return Err(SegmentError::Decode(match reader.format() {
                Some(f) => format!("{f:?} files are not read, only PNG and PGM"),
                None => "unknown file format (neither PNG nor PGM)".into(),
            }));
        }
        let mut decoder = reader
            .into_decoder()
            .map_err(|e| SegmentError::Decode(e.to_string()))?;
        use image::ImageDecoder;
        let (width, height) = decoder.dimensions();
        check_size(width, height, width as usize * height as usize)?;
        let colour = decoder.color_type();
        if colour != image::ColorType::L8 {
            return Err(SegmentError::Encoding {
                encoding: format!("{colour:?}"),
            });
        }
        let mut limits = image::Limits::default();
        limits.max_alloc = Some(MAX_PIXELS + 1024);
        decoder
            .set_limits(limits)
            .map_err(|e| SegmentError::Decode(e.to_string()))?;
        let mut pixels = vec![0u8; width as usize * height as usize];
        decoder
            .read_image(&mut pixels)
            .map_err(|e| SegmentError::Decode(e.to_string()))?;
        Mono8Image::new(width, height, pixels)
    }

    pub fn width(&self) -> u32 {
        self.width
    }

    pub fn height(&self) -> u32 {
        self.height
    }

    /// All pixels, row-major.
    pub fn pixels(&self) -> &[u8] {
        &self.pixels
    }

    /// Row `v` (`v < height`).
    pub fn row(&self, v: u32) -> &[u8] {
        let w = self.width as usize;
        &self.pixels[v as usize * w..(v as usize + 1) * w]
    }

    /// The grey level at `(u, v)`, `None` outside the image.
    pub fn get(&self, u: u32, v: u32) -> Option<u8> {
        (u < self.width && v < self.height)
            .then(|| self.pixels[v as usize * self.width as usize + u as usize])
    }

    /// Gives the buffer back (to reuse it for the next frame).
    pub fn into_pixels(self) -> Vec<u8> {
        self.pixels
    }
}

/// Non-zero dimensions, at most [`MAX_PIXELS`], and exactly `width * height` bytes.
fn check_size(width: u32, height: u32, len: usize) -> Result<(), SegmentError> {
    if width == 0 || height == 0 {
        return Err(SegmentError::ZeroSize { width, height });
    }
    let n = u64::from(width) * u64::from(height);
    if n > MAX_PIXELS {
        return Err(SegmentError::TooLarge {
            width,
            height,
            max: MAX_PIXELS,
        });
    }
    if len as u64 != n {
        return Err(SegmentError::LengthMismatch {
            width,
            height,
            expected: n,
            got: len,
        });
    }
    Ok(())
}
