//! The grey frame that every stage passes along: `u16` samples plus the bit
//! depth they came with, so 8- and 16-bit data share one code path while the
//! threshold still knows the range it works in.

use std::path::Path;

use image::{DynamicImage, GrayImage, ImageBuffer, Luma};

use crate::error::AnalysisError;

/// A grey image, row-major, `data[y * width + x]`, samples in `0..=2^bit_depth - 1`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GrayFrame {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// 8 or 16.
    pub bit_depth: u8,
    /// Samples, row-major.
    pub data: Vec<u16>,
}

impl GrayFrame {
    /// Wrap samples; panics if the buffer does not match the size or the depth
    /// is not 8 or 16 (a programming error, not bad input).
    pub fn new(width: u32, height: u32, bit_depth: u8, data: Vec<u16>) -> Self {
        assert!(
            bit_depth == 8 || bit_depth == 16,
            "bit depth must be 8 or 16"
        );
        assert_eq!(data.len(), width as usize * height as usize, "buffer size");
        GrayFrame {
            width,
            height,
            bit_depth,
            data,
        }
    }

    /// Largest representable sample.
    pub fn max_value(&self) -> u16 {
        if self.bit_depth == 8 {
            255
        } else {
            u16::MAX
        }
    }

    /// Sample at `(x, y)`.
    pub fn get(&self, x: u32, y: u32) -> u16 {
        self.data[y as usize * self.width as usize + x as usize]
    }

    /// Convert any decoded image: grey stays grey, colour becomes luma
    /// (Rec. 709 weights, as the `image` crate does); 8-bit data stays 8-bit,
    /// anything deeper becomes 16-bit.
    pub fn from_dynamic(img: &DynamicImage) -> Self {
        let (w, h) = (img.width(), img.height());
        match img {
            DynamicImage::ImageLuma8(g) => {
                GrayFrame::new(w, h, 8, g.as_raw().iter().map(|&v| v as u16).collect())
            }
            DynamicImage::ImageLuma16(g) => GrayFrame::new(w, h, 16, g.as_raw().clone()),
            DynamicImage::ImageLumaA8(_)
            | DynamicImage::ImageRgb8(_)
            | DynamicImage::ImageRgba8(_) => {
                let g = img.to_luma8();
                GrayFrame::new(w, h, 8, g.as_raw().iter().map(|&v| v as u16).collect())
            }
            _ => GrayFrame::new(w, h, 16, img.to_luma16().into_raw()),
        }
    }

    /// 8-bit view (16-bit samples keep their top byte).
    pub fn to_gray8(&self) -> GrayImage {
        let shift = if self.bit_depth == 16 { 8 } else { 0 };
        let buf = self.data.iter().map(|&v| (v >> shift) as u8).collect();
        GrayImage::from_raw(self.width, self.height, buf).expect("size checked in new")
    }

    /// 16-bit view (8-bit samples are scaled by 257 so 255 maps to 65535).
    pub fn to_gray16(&self) -> ImageBuffer<Luma<u16>, Vec<u16>> {
        let buf = if self.bit_depth == 8 {
            self.data.iter().map(|&v| v * 257).collect()
        } else {
            self.data.clone()
        };
        ImageBuffer::from_raw(self.width, self.height, buf).expect("size checked in new")
    }

    /// Save as an 8- or 16-bit grey PNG, keeping the frame's depth.
    pub fn save_png(&self, path: &Path) -> Result<(), AnalysisError> {
        let res = if self.bit_depth == 8 {
            self.to_gray8().save(path)
        } else {
            self.to_gray16().save(path)
        };
        res.map_err(|e| AnalysisError::BadImage {
            path: path.into(),
            message: format!("cannot write PNG: {e}"),
        })
    }
}
