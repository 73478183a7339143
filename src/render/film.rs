//! The film: linear RGB radiance per pixel, row-major, (0, 0) top-left.

use glam::Vec3;

#[derive(Clone, Debug, PartialEq)]
pub struct Film {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<Vec3>,
}

impl Film {
    pub fn new(width: u32, height: u32) -> Self {
        Self {
            width,
            height,
            pixels: vec![Vec3::ZERO; width as usize * height as usize],
        }
    }
    #[inline]
    pub fn get(&self, x: u32, y: u32) -> Vec3 {
        self.pixels[y as usize * self.width as usize + x as usize]
    }
    #[inline]
    pub fn set(&mut self, x: u32, y: u32, c: Vec3) {
        let w = self.width as usize;
        self.pixels[y as usize * w + x as usize] = c;
    }
    /// Copies a tile's row-major block to (x0, y0).
    pub fn blit(&mut self, x0: u32, y0: u32, width: u32, block: &[Vec3]) {
        let w = self.width as usize;
        for (row, chunk) in block.chunks_exact(width as usize).enumerate() {
            let start = (y0 as usize + row) * w + x0 as usize;
            self.pixels[start..start + chunk.len()].copy_from_slice(chunk);
        }
    }
}
