//! Contact sheet of a reference database.

use crate::vision::reference::ReferenceDb;

pub fn draw_reference_sheet(_db: &ReferenceDb) -> image::RgbImage {
    image::RgbImage::new(1, 1)
}
