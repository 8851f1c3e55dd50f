//! A synthetic 160x120 gray video (a textured figure swinging an arm over a static
//! background), shared by the feature tests and the feature benchmark.
#![allow(dead_code)] // each user takes what it needs

pub const W: usize = 160;
pub const H: usize = 120;

pub fn background(x: usize, y: usize) -> u8 {
    (60.0 + 20.0 * ((x as f32 * 0.3).sin() * (y as f32 * 0.2).cos())) as u8
}

/// Frame t: a static body (rectangle) and an arm (thick segment) rotating about the shoulder.
pub fn video(frames: usize) -> Vec<u8> {
    let mut out = Vec::with_capacity(W * H * frames);
    for t in 0..frames {
        let angle = 0.15 * t as f32;
        let (sx, sy) = (80.0f32, 50.0f32);
        let (ex, ey) = (sx + 35.0 * angle.cos(), sy + 35.0 * angle.sin());
        for y in 0..H {
            for x in 0..W {
                let (px, py) = (x as f32, y as f32);
                let body = (70.0..90.0).contains(&px) && (40.0..100.0).contains(&py);
                // Distance to the arm segment.
                let (dx, dy) = (ex - sx, ey - sy);
                let u = (((px - sx) * dx + (py - sy) * dy) / (dx * dx + dy * dy)).clamp(0.0, 1.0);
                let d = (px - sx - u * dx).hypot(py - sy - u * dy);
                let v = if d < 4.0 {
                    200 + ((u * 40.0) as u8 % 30)
                } else if body {
                    150
                } else {
                    background(x, y)
                };
                out.push(v);
            }
        }
    }
    out
}
