//! An RGB picture to draw charts on (lines, boxes, text through
//! embedded-graphics' primitives and mono fonts), written as PNG.

use std::path::Path;

use embedded_graphics::mono_font::{ascii::FONT_6X10, MonoTextStyle};
use embedded_graphics::pixelcolor::Rgb888;
use embedded_graphics::prelude::*;
use embedded_graphics::primitives::{Circle, Line, PrimitiveStyle, Rectangle};
use embedded_graphics::text::{Alignment, Baseline, Text, TextStyleBuilder};

use crate::error::{io_err, Error, Result};

/// A colour.
pub type Colour = Rgb888;

/// Black: frames, ticks, text.
pub const BLACK: Colour = Colour::new(0, 0, 0);

/// Width and height of a character of the font, in pixels.
pub const CHAR: (i32, i32) = (6, 10);

/// A picture in memory, white to start with.
#[derive(Debug, Clone)]
pub struct Canvas {
    width: u32,
    height: u32,
    rgb: Vec<u8>,
}

impl OriginDimensions for Canvas {
    fn size(&self) -> Size {
        Size::new(self.width, self.height)
    }
}

impl DrawTarget for Canvas {
    type Color = Rgb888;
    type Error = std::convert::Infallible;

    fn draw_iter<I>(&mut self, pixels: I) -> std::result::Result<(), Self::Error>
    where
        I: IntoIterator<Item = Pixel<Self::Color>>,
    {
        for Pixel(p, c) in pixels {
            self.set(p.x, p.y, c);
        }
        Ok(())
    }
}

/// Where text is anchored.
#[derive(Debug, Clone, Copy)]
pub enum Anchor {
    /// At its left end.
    Left,
    /// At its middle.
    Centre,
    /// At its right end.
    Right,
}

impl Canvas {
    /// A white picture of `width` × `height` pixels.
    pub fn new(width: u32, height: u32) -> Canvas {
        Canvas {
            width,
            height,
            rgb: vec![255; width as usize * height as usize * 3],
        }
    }

    /// Set one pixel (outside the picture: nothing).
    pub fn set(&mut self, x: i32, y: i32, c: Colour) {
        if x < 0 || y < 0 || x >= self.width as i32 || y >= self.height as i32 {
            return;
        }
        let k = (y as usize * self.width as usize + x as usize) * 3;
        self.rgb[k..k + 3].copy_from_slice(&[c.r(), c.g(), c.b()]);
    }

    /// Mix `c` into one pixel with weight `alpha` (0 to 1): shaded bands.
    pub fn blend(&mut self, x: i32, y: i32, c: Colour, alpha: f64) {
        if x < 0 || y < 0 || x >= self.width as i32 || y >= self.height as i32 {
            return;
        }
        let k = (y as usize * self.width as usize + x as usize) * 3;
        for (dst, src) in self.rgb[k..k + 3].iter_mut().zip([c.r(), c.g(), c.b()]) {
            *dst = (*dst as f64 * (1.0 - alpha) + src as f64 * alpha).round() as u8;
        }
    }

    /// A straight line `width` pixels wide.
    pub fn line(&mut self, from: (i32, i32), to: (i32, i32), c: Colour, width: u32) {
        let _ = Line::new(Point::new(from.0, from.1), Point::new(to.0, to.1))
            .into_styled(PrimitiveStyle::with_stroke(c, width))
            .draw(self);
    }

    /// A dashed line: `on` pixels drawn, `off` skipped.
    pub fn dashed(&mut self, from: (i32, i32), to: (i32, i32), c: Colour, on: i32, off: i32) {
        let (dx, dy) = (to.0 - from.0, to.1 - from.1);
        let steps = dx.abs().max(dy.abs()).max(1);
        for k in 0..=steps {
            if k % (on + off) < on {
                self.set(from.0 + dx * k / steps, from.1 + dy * k / steps, c);
            }
        }
    }

    /// A rectangle's outline, or filled.
    pub fn rect(&mut self, corner: (i32, i32), size: (u32, u32), c: Colour, filled: bool) {
        let style = if filled {
            PrimitiveStyle::with_fill(c)
        } else {
            PrimitiveStyle::with_stroke(c, 1)
        };
        let _ = Rectangle::new(Point::new(corner.0, corner.1), Size::new(size.0, size.1))
            .into_styled(style)
            .draw(self);
    }

    /// A small circle around `centre`.
    pub fn circle(&mut self, centre: (i32, i32), diameter: u32, c: Colour) {
        let r = diameter as i32 / 2;
        let _ = Circle::new(Point::new(centre.0 - r, centre.1 - r), diameter)
            .into_styled(PrimitiveStyle::with_stroke(c, 1))
            .draw(self);
    }

    /// One line of ASCII text whose middle height is at `at.1`.
    pub fn text(&mut self, text: &str, at: (i32, i32), anchor: Anchor, c: Colour) {
        let alignment = match anchor {
            Anchor::Left => Alignment::Left,
            Anchor::Centre => Alignment::Center,
            Anchor::Right => Alignment::Right,
        };
        let style = TextStyleBuilder::new()
            .alignment(alignment)
            .baseline(Baseline::Middle)
            .build();
        let _ = Text::with_text_style(
            text,
            Point::new(at.0, at.1),
            MonoTextStyle::new(&FONT_6X10, c),
            style,
        )
        .draw(self);
    }

    /// Write the picture as an 8-bit RGB PNG.
    pub fn write_png(&self, path: &Path) -> Result<()> {
        let png_err = |e: png::EncodingError| Error::Png {
            path: path.to_path_buf(),
            message: e.to_string(),
        };
        let file = std::fs::File::create(path).map_err(io_err(path))?;
        let mut encoder = png::Encoder::new(std::io::BufWriter::new(file), self.width, self.height);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header().map_err(png_err)?;
        writer.write_image_data(&self.rgb).map_err(png_err)?;
        writer.finish().map_err(png_err)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn drawing_changes_pixels_and_the_png_decodes() {
        let mut c = Canvas::new(40, 20);
        c.line((0, 0), (39, 0), Colour::BLACK, 1);
        c.text("Ab", (2, 10), Anchor::Left, Colour::RED);
        c.blend(39, 19, Colour::BLUE, 0.5);
        assert_eq!(&c.rgb[..3], &[0, 0, 0]);
        assert!(c.rgb.chunks(3).any(|p| p == [255, 0, 0]), "text drawn");
        let last = &c.rgb[c.rgb.len() - 3..];
        assert_eq!(last, &[128, 128, 255]);
        let dir = std::env::temp_dir().join(format!("simx-sweep-canvas-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("c.png");
        c.write_png(&path).unwrap();
        let decoder = png::Decoder::new(std::fs::File::open(&path).unwrap());
        let reader = decoder.read_info().unwrap();
        assert_eq!((reader.info().width, reader.info().height), (40, 20));
    }
}
